// The editor's server (src/cli/edit/server.hpp) on a real socket on 127.0.0.1, with
// cpp-httplib's client: the token, Host and Origin checks, what is served, bad and oversized
// requests, save, and the preview against `probedeform deform`.
#include <sys/socket.h>
#include <unistd.h>

#include <netinet/in.h>

#include <arpa/inet.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <thread>

#include <httplib.h>

#include "cli/cli_support.hpp"
#include "cli/edit/server.hpp"
#include "cli/edit/session.hpp"

namespace probedeform::testing {
namespace {

// A server on a free port of 127.0.0.1 over a copy of the tentacle's rig, 500 of its points.
class EditServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    rig = dir / "rig.json";
    fs::copy_file(asset("rigs/tentacle_swirl.json"), rig);
    session = std::make_unique<edit::Session>(rig.string(), asset("tentacle.ply"), 500);
    server = std::make_unique<edit::Server>(*session, 0, log);
    thread = std::thread([this] { server->run(); });
    client = std::make_unique<httplib::Client>("127.0.0.1", server->port());
    prefix = "/" + server->token() + "/";
    for (int i = 0; i < 200 && !client->Get(prefix + "api/scene"); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  void TearDown() override {
    server->stop();
    thread.join();
  }
  // The lines logged once `expected` are there (the server logs a request after answering it),
  // or after a second.
  std::size_t log_lines(std::size_t expected) const {
    std::size_t lines = 0;
    for (int i = 0; i < 100; ++i) {
      const std::string text = log.str();
      lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
      if (lines >= expected) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return lines;
  }
  int post(const std::string& api, const std::string& body) {
    const auto result = client->Post(prefix + "api/" + api, body, "text/plain");
    return result ? result->status : -1;
  }

  fs::path dir, rig;
  std::ostringstream log;
  std::unique_ptr<edit::Session> session;
  std::unique_ptr<edit::Server> server;
  std::thread thread;
  std::unique_ptr<httplib::Client> client;
  std::string prefix;
};

TEST_F(EditServerTest, EveryRequestNeedsTheToken) {
  ASSERT_EQ(server->token().size(), 32u);
  EXPECT_EQ(client->Get(prefix)->status, 200);
  EXPECT_NE(client->Get(prefix)->body.find("probedeform edit"), std::string::npos);
  EXPECT_EQ(client->Get("/")->status, 403);
  EXPECT_EQ(client->Get("/index.html")->status, 403);
  std::string wrong = server->token();
  wrong[0] = wrong[0] == 'a' ? 'b' : 'a';  // one digit off
  EXPECT_EQ(client->Get("/" + wrong + "/")->status, 403);
  EXPECT_EQ(client->Get("/" + wrong + "/api/scene")->status, 403);
  EXPECT_EQ(client->Post("/" + wrong + "/api/save", read_file(rig), "text/plain")->status, 403);
  // Each refusal is one line, which never shows the token.
  EXPECT_EQ(log_lines(5), 5u) << log.str();
  EXPECT_EQ(log.str().find(server->token()), std::string::npos);
  EXPECT_NE(log.str().find("403 GET /: no token"), std::string::npos) << log.str();
}

TEST_F(EditServerTest, ServesOnlyToThisServersHostAndOrigin) {
  // A page of another site whose name was rebound to 127.0.0.1 sends its own Host.
  EXPECT_EQ(client->Get(prefix, {{"Host", "attacker.example:" + std::to_string(server->port())}})->status, 403);
  EXPECT_EQ(client->Get(prefix, {{"Origin", "http://attacker.example"}})->status, 403);
  const std::string own = "http://127.0.0.1:" + std::to_string(server->port());
  EXPECT_EQ(client->Get(prefix, {{"Origin", own}})->status, 200);
  const auto saved =
      client->Post(prefix + "api/save", {{"Origin", "http://attacker.example"}}, read_file(rig), "text/plain");
  EXPECT_EQ(saved->status, 403);
  EXPECT_EQ(log_lines(3), 3u) << log.str();
  EXPECT_NE(log.str().find("Origin is not this server"), std::string::npos) << log.str();
}

TEST_F(EditServerTest, ServesItsOwnFilesOnly) {
  EXPECT_EQ(client->Get(prefix + "three.module.js")->status, 200);
  EXPECT_EQ(client->Get(prefix + "LICENSE-three.txt")->status, 200);
  for (const std::string path : {"../CMakeLists.txt", "..%2f..%2fetc%2fpasswd", "/etc/passwd", "package.json",
                                 "editor_test.mjs", "api/../index.html"}) {
    const auto result = client->Get(prefix + path);
    ASSERT_TRUE(result) << path;
    EXPECT_EQ(result->status, 404) << path;
  }
}

TEST_F(EditServerTest, MalformedAndOversizedRequestsAreOneLineEach) {
  EXPECT_EQ(post("preview", "{"), 400);
  EXPECT_EQ(post("preview?frame=abc", read_file(rig)), 400);
  EXPECT_EQ(post("weights?probe=7", read_file(rig)), 400);
  EXPECT_EQ(log_lines(3), 3u) << log.str();
  EXPECT_NE(log.str().find("frame: expected a number, got 'abc'"), std::string::npos) << log.str();
  EXPECT_EQ(post("save", std::string(edit::kBodyLimit + 1, ' ')), 413);
  EXPECT_EQ(log_lines(4), 4u) << log.str();
  EXPECT_NE(log.str().find("413 POST /TOKEN/api/save: request body too large"), std::string::npos) << log.str();
  // Bytes that are no HTTP at all, on a raw socket: refused, and the server still answers.
  const int socket_fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(server->port()));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(socket_fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  const char garbage[] = "\x01\x02 NOT HTTP\r\n\r\n";
  ASSERT_GT(::write(socket_fd, garbage, sizeof garbage - 1), 0);
  char answer[256] = {};
  (void)::read(socket_fd, answer, sizeof answer - 1);
  ::close(socket_fd);
  EXPECT_EQ(std::string(answer).rfind("HTTP/1.1 400", 0), 0u) << answer;
  EXPECT_EQ(client->Get(prefix)->status, 200);
  EXPECT_EQ(read_file(rig), read_file(asset("rigs/tentacle_swirl.json")));  // nothing saved
}

TEST_F(EditServerTest, SaveWritesTheRigAloneWholeAndKeepsWhatItWasSent) {
  const std::string before = read_file(rig);
  // A rig deform refuses is not saved.
  EXPECT_EQ(post("save", R"({"version": 1, "probes": [{"radius": -1}]})"), 400);
  EXPECT_EQ(read_file(rig), before);
  // The page's rig with a note the editor does not know: saved byte for byte.
  nlohmann::json edited = nlohmann::json::parse(before);
  edited["_note"] = "placed by hand";
  edited["probes"][1]["strength"] = 0.5;
  const std::string text = edited.dump(2) + "\n";
  EXPECT_EQ(post("save", text), 200);
  EXPECT_EQ(read_file(rig), text);
  // Nothing else in the folder: no temporary file left, no other path written.
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.path() == rig ? 1 : 100;
  EXPECT_EQ(files, 1u);
  const RunResult deformed = run(
      "deform " + rig.string() + " " + asset("tentacle.ply") + " -o " + (dir / "out.ply").string() + " --quiet", dir);
  EXPECT_EQ(deformed.status, 0) << deformed.err;
}

TEST_F(EditServerTest, PreviewIsWhatDeformWritesForTheSubset) {
  // 500 of the tentacle's 1938 points, one from each of 500 strata of the file's order.
  const auto& subset = session->subset();
  ASSERT_EQ(subset.size(), 500u);
  EXPECT_EQ(session->input_points(), 1938u);
  for (std::size_t s = 0; s < subset.size(); ++s) {
    EXPECT_GE(subset[s], s * 1938 / 500);
    EXPECT_LT(subset[s], (s + 1) * 1938 / 500);
  }
  const auto answer = client->Post(prefix + "api/preview?frame=12", read_file(rig), "text/plain");
  ASSERT_EQ(answer->status, 200) << answer->body;
  ASSERT_EQ(answer->body.size(), 500u * 3 * sizeof(float));
  std::vector<float> preview(500 * 3);
  std::memcpy(preview.data(), answer->body.data(), answer->body.size());

  const fs::path out = dir / "deformed.xyz";
  const RunResult r = run("deform " + rig.string() + " " + asset("tentacle.ply") + " -o " + out.string() +
                              " --frame 12 --backend simd --quiet",
                          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(read_file(out));
  std::vector<double> all;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream numbers(line);
    double x, y, z;
    numbers >> x >> y >> z;
    all.insert(all.end(), {x, y, z});
  }
  ASSERT_EQ(all.size(), 1938u * 3);
  double largest = 0.0, moved = 0.0;
  const std::vector<float> rest = session->rest_positions();
  for (std::size_t i = 0; i < subset.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      largest = std::max(largest, std::abs(all[3 * subset[i] + c] - preview[3 * i + c]));
      moved = std::max(moved, std::abs(double(rest[3 * i + c]) - preview[3 * i + c]));
    }
  }
  EXPECT_LT(largest, 1e-5);  // float rounding of points within a few units of the origin
  EXPECT_GT(moved, 0.1);     // the swirl moves the tip at frame 12: the preview is no copy of the rest
}

TEST(StratifiedSubset, AllPointsWhenTheyFitElseOnePerStratum) {
  EXPECT_EQ(edit::stratified_subset(5, 10), (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  const auto subset = edit::stratified_subset(1000, 10);
  ASSERT_EQ(subset.size(), 10u);
  for (std::size_t s = 0; s < 10; ++s) {
    EXPECT_GE(subset[s], 100 * s);
    EXPECT_LT(subset[s], 100 * (s + 1));
  }
  EXPECT_EQ(subset, edit::stratified_subset(1000, 10));  // the same every run
}

}  // namespace
}  // namespace probedeform::testing
