// The editor's server (src/cli/edit/server.hpp) on a real socket on 127.0.0.1, with
// cpp-httplib's client: the token, Host and Origin checks, what is served, bad and oversized
// requests, save, and the preview against `probedeform deform`.
#include <sys/socket.h>
#include <unistd.h>

#include <netinet/in.h>

#include <arpa/inet.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <httplib.h>

#include "cli/cli_support.hpp"
#include "cli/edit/server.hpp"
#include "cli/edit/session.hpp"

namespace probedeform::testing {
namespace {

// A server on a free port of 127.0.0.1 over a copy of the tentacle's rig, 500 of its points
// (start() puts another input in its place).
class EditServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    rig = dir / "rig.json";
    fs::copy_file(asset("rigs/tentacle_swirl.json"), rig);
    start(asset("tentacle.ply"), 500);
  }
  // The server, the session and the client over `input` (at most `budget` points shown).
  void start(const std::string& input, std::size_t budget) {
    if (server) {
      TearDown();
      server.reset();  // before the session it serves
    }
    session = std::make_unique<edit::Session>(rig.string(), input, budget);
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
  // An answer of 200 as floats (or uint32s).
  template <typename T>
  std::vector<T> values(const httplib::Result& answer) {
    EXPECT_TRUE(answer);
    if (!answer) return {};
    EXPECT_EQ(answer->status, 200) << answer->body;
    EXPECT_EQ(answer->body.size() % sizeof(T), 0u);
    std::vector<T> out(answer->body.size() / sizeof(T));
    std::memcpy(out.data(), answer->body.data(), out.size() * sizeof(T));
    return out;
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

TEST_F(EditServerTest, AnswersHeldAtOnceAreEachTheirOwnAndTheirBuffersAreReused) {
  // The server sends an answer from the session's buffer after preview returns: a later
  // request, on another connection, must not write into an answer still being sent.
  const std::string text = read_file(rig);
  edit::Session::Floats at_12 = session->preview(text, 12.0);
  const std::vector<float> kept = *at_12;
  edit::Session::Floats at_1 = session->preview(text, 1.0);
  ASSERT_NE(at_1->data(), at_12->data());
  EXPECT_EQ(*at_12, kept);
  EXPECT_NE(*at_1, kept);  // the swirl moves the tip between frames 1 and 12
  // Once dropped, the next answer writes into memory already there, with the same values.
  const float* memory = at_12->data();
  at_12.reset();
  const edit::Session::Floats again = session->preview(text, 12.0);
  EXPECT_EQ(again->data(), memory);
  EXPECT_EQ(*again, kept);
  // Weights likewise, in buffers of their own (one value a point, not three).
  const edit::Session::Floats probe_1 = session->weights(text, 12.0, 1);
  const std::vector<float> weights = *probe_1;
  ASSERT_EQ(weights.size(), 500u);
  const edit::Session::Floats probe_0 = session->weights(text, 12.0, 0);
  EXPECT_EQ(*probe_1, weights);
  EXPECT_NE(*probe_0, weights);
}

// A binary PLY of float x y z mask, the tentacle's box sampled on a lattice, the mask running
// from below 0 to above 1 (clamped by the deformer) along the points.
fs::path write_masked_ply(const fs::path& path, std::size_t n) {
  std::string text = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) +
                     "\nproperty float x\nproperty float y\nproperty float z\nproperty float mask\nend_header\n";
  for (std::size_t i = 0; i < n; ++i) {
    const float point[4] = {-0.6f + 0.2f * float(i % 7), -0.4f + 0.2f * float((i / 7) % 5), 3.5f * float(i) / float(n),
                            -0.25f + 1.5f * float(i) / float(n)};
    text.append(reinterpret_cast<const char*>(point), sizeof point);
  }
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// The x y z of each vertex of a binary PLY of 4 floats a vertex (what deform writes for it).
std::vector<float> ply_positions(const fs::path& path) {
  const std::string text = read_file(path);
  const std::size_t body = text.find("end_header\n") + 11;
  std::vector<float> all((text.size() - body) / sizeof(float)), xyz;
  std::memcpy(all.data(), text.data() + body, all.size() * sizeof(float));
  for (std::size_t i = 0; i + 3 < all.size(); i += 4) xyz.insert(xyz.end(), {all[i], all[i + 1], all[i + 2]});
  return xyz;
}

TEST_F(EditServerTest, PreviewScalesTheWeightsByTheMaskAsDeformDoes) {
  constexpr std::size_t kPoints = 700, kShown = 200;  // a subset: the mask is read at its indices
  const fs::path input = write_masked_ply(dir / "masked.ply", kPoints);
  nlohmann::json masked = nlohmann::json::parse(read_file(rig));
  masked["weights"]["mask"] = "mask";
  const std::string unmasked_text = read_file(rig), masked_text = masked.dump(2);
  start(input.string(), kShown);  // the rig file has no mask: the page's rig is the first to name it
  const std::vector<float> preview =
      values<float>(client->Post(prefix + "api/preview?frame=12", masked_text, "text/plain"));
  ASSERT_EQ(preview.size(), 3 * kShown);
  std::ofstream(rig) << masked_text;
  start(input.string(), kShown);  // now the rig file's mask, read with the points
  EXPECT_EQ(values<float>(client->Post(prefix + "api/preview?frame=12", masked_text, "text/plain")), preview);

  const fs::path out = dir / "deformed.ply";
  const RunResult r = run(
      "deform " + rig.string() + " " + input.string() + " -o " + out.string() + " --frame 12 --backend simd --quiet",
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<float> deformed = ply_positions(out);
  ASSERT_EQ(deformed.size(), 3 * kPoints);
  const auto& subset = session->subset();
  for (std::size_t i = 0; i < kShown; ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      // The same float kernel on the same doubles, each rounded to float once: the same bits.
      ASSERT_EQ(preview[3 * i + c], deformed[3 * subset[i] + c]) << "point " << subset[i] << " coordinate " << c;
    }
  }
  // The mask matters: without it the points whose mask is below 1 land elsewhere.
  const std::vector<float> unmasked =
      values<float>(client->Post(prefix + "api/preview?frame=12", unmasked_text, "text/plain"));
  ASSERT_EQ(unmasked.size(), preview.size());
  double largest = 0.0;
  for (std::size_t k = 0; k < preview.size(); ++k)
    largest = std::max(largest, std::abs(double(preview[k]) - unmasked[k]));
  EXPECT_GT(largest, 0.1);
  // The weights view is masked too: a point whose mask is 0 or below weighs nothing.
  const std::vector<float> weights =
      values<float>(client->Post(prefix + "api/weights?frame=12&probe=1", masked_text, "text/plain"));
  ASSERT_EQ(weights.size(), kShown);
  EXPECT_EQ(weights[0], 0.0f);
  EXPECT_GT(weights[kShown - 1], 0.0f);
  // A mask the input lacks: refused as deform refuses it.
  masked["weights"]["mask"] = "nonesuch";
  const auto refused = client->Post(prefix + "api/preview?frame=12", masked.dump(), "text/plain");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 400);
  EXPECT_NE(refused->body.find("masked.ply: the rig's weights.mask names attribute 'nonesuch'"), std::string::npos)
      << refused->body;
}

TEST_F(EditServerTest, FacesAreTheMeshsTrianglesWhereEveryVertexIsShown) {
  // The tentacle is a mesh, but 500 of its 1938 vertices are shown: no faces.
  const auto decimated = client->Get(prefix + "api/faces");
  ASSERT_TRUE(decimated);
  EXPECT_EQ(decimated->status, 200);
  EXPECT_EQ(decimated->body.size(), 0u);
  // A quad and a triangle: the quad fanned from its first corner.
  const fs::path obj = dir / "mesh.obj";
  std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 1\nf 1 2 3 4\nf 2 5 3\n";
  start(obj.string(), edit::kPreviewBudget);
  EXPECT_EQ(values<std::uint32_t>(client->Get(prefix + "api/faces")),
            (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 1, 4, 2}));
  // As every request: not without the token, and only by GET.
  std::string wrong = server->token();
  wrong[0] = wrong[0] == 'a' ? 'b' : 'a';
  EXPECT_EQ(client->Get("/" + wrong + "/api/faces")->status, 403);
  EXPECT_EQ(client->Get("/api/faces")->status, 403);
  EXPECT_EQ(post("faces", ""), 404);
  // A point cloud has none.
  start(asset("sphere.xyz"), edit::kPreviewBudget);
  const auto cloud = client->Get(prefix + "api/faces");
  ASSERT_TRUE(cloud);
  EXPECT_EQ(cloud->status, 200);
  EXPECT_EQ(cloud->body.size(), 0u);
  EXPECT_GT(session->subset().size(), 0u);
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
