#include "cli/edit/server.hpp"

#include <cerrno>
#include <cstdlib>
#include <random>
#include <string_view>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "cli/edit/assets.hpp"
#include "pipeline/one_line.hpp"
#include "util/error.hpp"

namespace probedeform::edit {

namespace {

constexpr int kForbidden = 403;

bool is_loopback(const std::string& address) {
  return address.rfind("127.", 0) == 0 || address == "::1" || address.rfind("::ffff:127.", 0) == 0;
}

// Compares without stopping at the first difference, so that timing tells nothing of the token.
bool same_secret(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char difference = 0;
  for (std::size_t i = 0; i < a.size(); ++i) difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  return difference == 0;
}

// Little-endian on every machine this builds for (x86-64, arm64), as the page reads them.
template <typename T>
std::string bytes_of(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// `floats` as the answer's body, sent straight from the session's buffer, which is held until
// the answer is gone (then the next answer reuses it).
void send_floats(httplib::Response& response, Session::Floats floats) {
  const std::size_t size = sizeof(float) * floats->size();
  if (size == 0) {  // httplib asks a provider for a length above 0
    response.set_content("", "application/octet-stream");
    return;
  }
  response.set_content_provider(
      size, "application/octet-stream",
      [floats = std::move(floats)](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        return sink.write(reinterpret_cast<const char*>(floats->data()) + offset, length);
      });
}

// A query parameter as a finite number; InputError naming it otherwise.
double number_parameter(const httplib::Request& request, const char* name, double fallback) {
  if (!request.has_param(name)) return fallback;
  const std::string text = request.get_param_value(name);
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno != 0 || !std::isfinite(value)) {
    throw InputError(std::string(name) + ": expected a number, got '" + text + "'");
  }
  return value;
}

}  // namespace

std::string_view content_type(std::string_view name) {
  const auto ends_with = [&](std::string_view suffix) {
    return name.size() >= suffix.size() && name.substr(name.size() - suffix.size()) == suffix;
  };
  if (ends_with(".html")) return "text/html; charset=utf-8";
  if (ends_with(".js")) return "text/javascript; charset=utf-8";
  if (ends_with(".css")) return "text/css; charset=utf-8";
  if (ends_with(".json")) return "application/json";
  return "text/plain; charset=utf-8";
}

std::string random_token() {
  std::random_device source;
  std::string token;
  for (int i = 0; i < 4; ++i) {
    char part[9];
    std::snprintf(part, sizeof part, "%08x", static_cast<unsigned>(source()));
    token += part;
  }
  return token;
}

struct Server::State {
  Session& session;
  std::ostream& log;
  std::mutex log_mutex;
  httplib::Server http;
  std::string token = random_token();
  int port = 0;

  State(Session& s, std::ostream& l) : session(s), log(l) {}

  // The request's path with the token elided, for the log.
  std::string shown_path(const std::string& path) const {
    std::string shown = path;
    if (const auto at = shown.find(token); at != std::string::npos) shown.replace(at, token.size(), "TOKEN");
    return shown;
  }

  // Why the request is refused before any route, or empty.
  std::string refusal(const httplib::Request& request) const {
    if (!is_loopback(request.remote_addr)) return "not from a loopback address";
    const std::string host = request.get_header_value("Host");
    const std::string port_text = std::to_string(port);
    if (host != "127.0.0.1:" + port_text && host != "localhost:" + port_text) return "Host is not this server";
    if (request.has_header("Origin")) {
      const std::string origin = request.get_header_value("Origin");
      if (origin != "http://127.0.0.1:" + port_text && origin != "http://localhost:" + port_text) {
        return "Origin is not this server";
      }
    }
    const std::string& path = request.path;
    if (path.size() < token.size() + 2 || path[0] != '/' || path[token.size() + 1] != '/' ||
        !same_secret(std::string_view(path).substr(1, token.size()), token)) {
      return "no token";
    }
    return "";
  }

  void route(const httplib::Request& request, httplib::Response& response) {
    const std::string name = request.path.substr(token.size() + 2);
    const bool get = request.method == "GET" || request.method == "HEAD", post = request.method == "POST";
    if (name.rfind("api/", 0) != 0) {
      const std::string file = name.empty() ? "index.html" : name;
      const auto bytes = embedded_file(file);
      if (!get || !bytes) {
        response.status = get ? 404 : 405;
        response.set_content(get ? "no such file" : "only GET", "text/plain");
        return;
      }
      response.set_content(std::string(*bytes), std::string(content_type(file)).c_str());
      return;
    }
    const std::string api = name.substr(4);
    const double frame = number_parameter(request, "frame", 1.0);
    if (get && api == "scene") {
      const nlohmann::json scene = {{"rig", session.rig_text()},
                                    {"rig_path", session.rig_path()},
                                    {"input", session.input_path()},
                                    {"points", session.input_points()},
                                    {"shown", session.subset().size()}};
      response.set_content(scene.dump(), "application/json");
    } else if (get && api == "points") {
      response.set_content(bytes_of(session.rest_positions()), "application/octet-stream");
    } else if (get && api == "subset") {
      const std::vector<std::uint32_t> indices(session.subset().begin(), session.subset().end());
      response.set_content(bytes_of(indices), "application/octet-stream");
    } else if (get && api == "faces") {
      response.set_content(bytes_of(session.triangles()), "application/octet-stream");
    } else if (post && api == "preview") {
      send_floats(response, session.preview(request.body, frame));
    } else if (post && api == "weights") {
      const double probe = number_parameter(request, "probe", 0.0);
      if (probe < 0 || probe != static_cast<double>(static_cast<std::size_t>(probe))) {
        throw InputError("probe: expected an index");
      }
      send_floats(response, session.weights(request.body, frame, static_cast<std::size_t>(probe)));
    } else if (post && api == "frames") {
      response.set_content(session.probe_frames(request.body, frame), "application/json");
    } else if (post && api == "save") {
      session.save(request.body);
      response.set_content(nlohmann::json({{"saved", session.rig_path()}}).dump(), "application/json");
    } else {
      response.status = 404;
      response.set_content("no such request", "text/plain");
    }
  }

  void log_line(const httplib::Request& request, const httplib::Response& response) {
    if (response.status < 400) return;
    std::string why =
        response.body.empty() ? (response.status == 413 ? "request body too large" : "bad request") : response.body;
    const std::lock_guard lock(log_mutex);
    log << "probedeform: edit: " << response.status << ' ' << (request.method.empty() ? "?" : request.method) << ' '
        << one_line(shown_path(request.path.empty() ? "?" : request.path)) << ": " << one_line(why) << '\n'
        << std::flush;
  }
};

Server::Server(Session& session, int port, std::ostream& log, std::size_t body_limit)
    : state_(std::make_unique<State>(session, log)) {
  State& state = *state_;
  httplib::Server& http = state.http;
  http.set_payload_max_length(body_limit);
  http.set_read_timeout(10, 0);
  http.set_keep_alive_max_count(1000);
  // The checks come before any route (and before a body is read); the routes take every path.
  http.set_pre_routing_handler([&state](const httplib::Request& request, httplib::Response& response) {
    const std::string why = state.refusal(request);
    if (why.empty()) return httplib::Server::HandlerResponse::Unhandled;
    response.status = kForbidden;
    response.set_content(why, "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  const auto handle = [&state](const httplib::Request& request, httplib::Response& response) {
    try {
      state.route(request, response);
    } catch (const EnvironmentError& error) {
      response.status = 500;
      response.set_content(error.what(), "text/plain");
    } catch (const Error& error) {
      response.status = 400;
      response.set_content(error.what(), "text/plain");
    } catch (const std::exception& error) {
      response.status = 500;
      response.set_content(std::string("internal error: ") + error.what(), "text/plain");
    }
    response.set_header("Cache-Control", "no-store");
  };
  http.Get(".*", handle);
  http.Post(".*", handle);
  http.Put(".*", handle);
  http.Patch(".*", handle);
  http.Delete(".*", handle);
  http.Options(".*", handle);
  http.set_logger([&state](const httplib::Request& request, const httplib::Response& response) {
    state.log_line(request, response);
  });
  if (port < 0 || port > 65535) throw InputError("--port: " + std::to_string(port) + " is not a port (0 to 65535)");
  if (port == 0) {
    state.port = http.bind_to_any_port("127.0.0.1");
    if (state.port <= 0) throw InputError("--port: cannot listen on 127.0.0.1");
  } else {
    if (!http.bind_to_port("127.0.0.1", port)) {
      throw InputError("--port: cannot listen on 127.0.0.1:" + std::to_string(port) + " (in use?)");
    }
    state.port = port;
  }
}

Server::~Server() { stop(); }

int Server::port() const { return state_->port; }
const std::string& Server::token() const { return state_->token; }
std::string Server::url() const { return "http://127.0.0.1:" + std::to_string(port()) + "/" + token() + "/"; }
bool Server::run() { return state_->http.listen_after_bind(); }
void Server::stop() { state_->http.stop(); }

}  // namespace probedeform::edit
