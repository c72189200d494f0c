// The viewer's server. One thread per connection: HTTP requests get the embedded page, a
// WebSocket upgrade gets a session that renders the newest request it has (latest wins), in
// turn with the other sessions (a FIFO ticket lock: rendering is shared fairly).
#include "view_server.h"

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <list>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <tuple>

#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/spectrum.h"
#include "io/image_output.h"
#include "io/volume_io.h"

namespace fvr::server {

extern const std::string_view web_index_html, web_app_js, web_style_css;

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;
using json = nlohmann::json;

// Rendering in arrival order across sessions.
class TicketLock {
 public:
  void lock() {
    std::unique_lock l(m_);
    const unsigned long mine = next_++;
    cv_.wait(l, [&] { return serving_ == mine; });
  }
  void unlock() {
    std::lock_guard l(m_);
    ++serving_;
    cv_.notify_all();
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  unsigned long next_ = 0, serving_ = 0;
};

// The spectra the viewers use: the default, and a few made for requested tolerances.
class Spectra {
 public:
  Spectra(const Volume& v, int threads) : volume_(v), threads_(threads) {
    SpectrumOptions o;
    o.threads = threads;
    by_tolerance_.emplace(0.0, std::make_shared<Spectrum>(v, o));
  }
  std::shared_ptr<const Spectrum> get(double tolerance) {
    std::lock_guard l(m_);
    auto it = by_tolerance_.find(tolerance);
    if (it != by_tolerance_.end()) return it->second;
    if (by_tolerance_.size() >= 3) by_tolerance_.erase(std::prev(by_tolerance_.end()));
    SpectrumOptions o;
    o.threads = threads_;
    o.tolerance = tolerance;
    return by_tolerance_.emplace(tolerance, std::make_shared<Spectrum>(volume_, o)).first->second;
  }
  const Spectrum& base() { return *by_tolerance_.at(0.0); }

 private:
  const Volume& volume_;
  int threads_;
  std::mutex m_;
  std::map<double, std::shared_ptr<const Spectrum>> by_tolerance_;
};

struct Shared {
  Spectra* spectra = nullptr;
  const Volume* volume = nullptr;
  ViewServerOptions options;
  TicketLock render_lock;
  std::atomic<bool> stopping{false};
  std::mutex sockets_mutex;
  std::list<tcp::socket*> sockets;  // open connections, closed on shutdown
};

// --- Request validation -----------------------------------------------------------------

Vec3 vec3(const json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
    throw UsageError(std::string(key) + " must be an array of three numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) throw UsageError(std::string(key) + " must hold numbers");
    v[i] = j[key][i].get<double>();
    if (!std::isfinite(v[i])) throw UsageError(std::string(key) + " must be finite");
  }
  return v;
}

double number(const json& j, const char* key, double fallback, double lo, double hi) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number()) throw UsageError(std::string(key) + " must be a number");
  const double v = j[key].get<double>();
  if (!std::isfinite(v) || v < lo || v > hi) throw UsageError(std::string(key) + " out of range");
  return v;
}

struct Request {
  long id = 0;
  std::string type;
  View view;
  ProjectOptions project;
  std::optional<std::pair<double, double>> window;
  bool invert = false;
  double tolerance = 0;
};

// The request's id, when the message has a numeric one (errors echo it).
long request_id(const std::string& text) {
  try {
    const json j = json::parse(text);
    if (j.is_object() && j.contains("id") && j["id"].is_number_integer())
      return j["id"].get<long>();
  } catch (const std::exception&) {
  }
  return 0;
}

Request parse_request(const std::string& text, const Shared& s) {
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception&) {
    throw UsageError("the message is not JSON");
  }
  if (!j.is_object() || !j.contains("type") || !j["type"].is_string())
    throw UsageError("the message has no type");
  Request r;
  r.type = j["type"].get<std::string>();
  if (r.type != "render" && r.type != "save") throw UsageError("unknown message type");
  r.id = static_cast<long>(number(j, "id", 0, -1e15, 1e15));
  const int max = s.options.max_size;
  ViewRequest v;
  v.direction = vec3(j, "direction");
  v.up = vec3(j, "up");
  v.center = vec3(j, "center");
  v.width = static_cast<int>(number(j, "width", 0, 1, max));
  v.height = static_cast<int>(number(j, "height", 0, 1, max));
  if (v.width < 1 || v.height < 1) throw UsageError("width and height are required");
  v.pixel_spacing = number(j, "pixel_spacing", 0, 1e-6, 1e6);
  const auto& g = s.spectra->base().geometry();
  r.view = resolve_view(v, g);
  r.project.level = r.type == "save" ? 0 : static_cast<int>(number(j, "level", 0, 0, 6));
  if (j.contains("filter") && j["filter"].is_string() && !j["filter"].get<std::string>().empty())
    r.project.filter =
        FrequencyFilter::parse(j["filter"].get<std::string>(), 1 / (8 * g.min_spacing()));
  if (j.contains("window") && j["window"].is_array()) {
    if (j["window"].size() != 2 || !j["window"][0].is_number() || !j["window"][1].is_number())
      throw UsageError("window must be \"auto\" or [lo, hi]");
    const double lo = j["window"][0].get<double>(), hi = j["window"][1].get<double>();
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo))
      throw UsageError("window needs finite lo < hi");
    r.window = std::pair{lo, hi};
  }
  r.invert = j.contains("invert") && j["invert"].is_boolean() && j["invert"].get<bool>();
  r.tolerance = number(j, "tolerance", 0, 0, 0.1);
  if (r.tolerance > 0 && r.tolerance < 2e-7) throw UsageError("tolerance below 2e-7");
  return r;
}

// --- HTTP -------------------------------------------------------------------------------

template <typename Body>
void send(tcp::socket& socket, http::response<Body>& res) {
  res.prepare_payload();
  http::write(socket, res);
}

void serve_http(tcp::socket& socket, const http::request<http::string_body>& req) {
  http::response<http::string_body> res;
  res.version(req.version());
  res.set(http::field::server, "fvr");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(false);
  const std::string target(req.target());
  if (req.method() != http::verb::get) {
    res.result(http::status::method_not_allowed);
    res.body() = "only GET\n";
  } else if (target == "/" || target == "/index.html") {
    res.set(http::field::content_type, "text/html; charset=utf-8");
    res.body() = std::string(web_index_html);
  } else if (target == "/app.js") {
    res.set(http::field::content_type, "text/javascript; charset=utf-8");
    res.body() = std::string(web_app_js);
  } else if (target == "/style.css") {
    res.set(http::field::content_type, "text/css; charset=utf-8");
    res.body() = std::string(web_style_css);
  } else {
    res.result(http::status::not_found);
    res.body() = "not found\n";
  }
  send(socket, res);
}

// --- WebSocket session ------------------------------------------------------------------

json info_message(Shared& s) {
  const Volume& v = *s.volume;
  const auto& g = s.spectra->base().geometry();
  const View def = resolve_view({}, g);
  const auto [lo, hi] = value_range(v);
  // Window presets from the histogram of a typical projection (the default view): the
  // percentiles that bound all of it, its thinner part and its denser part
  const Image img = s.spectra->base().project(def);
  std::vector<float> sorted = img.pixels;
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&](double q) {
    return static_cast<double>(sorted[static_cast<std::size_t>(q * (sorted.size() - 1))]);
  };
  json presets = json::array();
  for (const auto& [name, lo, hi] :
       {std::tuple{"full range (0.5-99.5 %)", 0.005, 0.995},
        std::tuple{"thin (1-60 %)", 0.01, 0.60}, std::tuple{"dense (40-99.9 %)", 0.40, 0.999}})
    if (at(hi) > at(lo)) presets.push_back({{"name", name}, {"window", {at(lo), at(hi)}}});
  return {{"type", "info"},
          {"size", {v.size[0], v.size[1], v.size[2]}},
          {"spacing", {v.spacing.x, v.spacing.y, v.spacing.z}},
          {"center", {def.center.x, def.center.y, def.center.z}},
          {"extent", 2 * g.projected_half_extent(def.right)},
          {"range", {lo, hi}},
          {"presets", presets},
          {"default_width", def.width},
          {"default_height", def.height},
          {"pixel_spacing", def.pixel_spacing},
          {"source", s.options.source_args},
          {"max_size", s.options.max_size},
          {"labels", s.options.source_args.find("--phantom") == std::string::npos}};
}

void run_session(Shared& s, websocket::stream<tcp::socket>& ws) {
  ws.read_message_max(64 * 1024);
  ws.text(true);
  ws.write(boost::asio::buffer(info_message(s).dump()));
  beast::flat_buffer buffer;
  std::optional<Request> pending_save, pending_render;
  const auto reply_error = [&](long id, const std::string& message) {
    ws.text(true);
    ws.write(boost::asio::buffer(json{{"type", "error"}, {"id", id}, {"message", message}}.dump()));
  };
  while (!s.stopping) {
    // Wait for a message when nothing is pending, then take everything already queued: only
    // the newest request is rendered
    const bool idle = !pending_save && !pending_render;
    while (idle || ws.next_layer().available() > 0) {
      buffer.clear();
      ws.read(buffer);
      if (!ws.got_text()) {
        reply_error(0, "binary messages are not accepted");
        continue;
      }
      const std::string text = beast::buffers_to_string(buffer.data());
      try {
        Request r = parse_request(text, s);
        (r.type == "save" ? pending_save : pending_render) = std::move(r);
      } catch (const Error& e) {
        reply_error(request_id(text), e.what());
      }
      if (ws.next_layer().available() == 0) break;
    }
    // A save first (it asked for an exact file), then the newest view
    std::optional<Request>& next = pending_save ? pending_save : pending_render;
    if (!next) continue;
    const Request r = std::move(*next);
    next.reset();

    // Render in turn with the other sessions
    Image img;
    double ms = 0;
    try {
      const auto spectrum = s.spectra->get(r.tolerance);
      std::lock_guard turn(s.render_lock);
      const auto t0 = std::chrono::steady_clock::now();
      img = spectrum->project(r.view, r.project);
      ms = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    } catch (const Error& e) {
      reply_error(r.id, e.what());
      continue;
    }
    const auto window = r.window ? *r.window : io::auto_window(img);
    if (r.type == "render") {
      const std::vector<std::uint8_t> grey = io::grey8(img, window, r.invert);
      ws.text(true);
      ws.write(boost::asio::buffer(json{{"type", "frame"},
                                        {"id", r.id},
                                        {"width", img.width},
                                        {"height", img.height},
                                        {"ms", ms},
                                        {"level", r.project.level},
                                        {"window", {window.first, window.second}}}
                                       .dump()));
      ws.binary(true);
      ws.write(boost::asio::buffer(grey));
    } else {
      // The PNG fvr render writes for this view
      io::OutputOptions out;
      out.window = window;
      out.invert = r.invert;
      const auto dir = std::filesystem::temp_directory_path();
      const std::string path =
          (dir / ("fvr-view-" + std::to_string(::getpid()) + "-" +
                  std::to_string(reinterpret_cast<std::uintptr_t>(&ws)) + ".png"))
              .string();
      io::write_image(img, path, out);
      std::ifstream in(path, std::ios::binary);
      const std::string png((std::istreambuf_iterator<char>(in)), {});
      std::filesystem::remove(path);
      ws.text(true);
      ws.write(
          boost::asio::buffer(json{{"type", "png"}, {"id", r.id}, {"bytes", png.size()}}.dump()));
      ws.binary(true);
      ws.write(boost::asio::buffer(png));
    }
  }
}

// Keeps a connection's socket where shutdown can reach it, for as long as it lives.
class Registered {
 public:
  Registered(Shared& s, tcp::socket* socket) : s_(s), socket_(socket) {
    std::lock_guard l(s_.sockets_mutex);
    s_.sockets.push_back(socket_);
    if (s_.stopping) {
      beast::error_code ec;
      socket_->shutdown(tcp::socket::shutdown_both, ec);
    }
  }
  ~Registered() {
    std::lock_guard l(s_.sockets_mutex);
    s_.sockets.remove(socket_);
  }

 private:
  Shared& s_;
  tcp::socket* socket_;
};

void handle_connection(Shared& s, tcp::socket socket) {
  try {
    std::optional<Registered> registered(std::in_place, s, &socket);
    beast::flat_buffer buffer;
    http::request_parser<http::string_body> parser;
    parser.header_limit(8 * 1024);
    parser.body_limit(16 * 1024);
    http::read(socket, buffer, parser);
    auto req = parser.release();
    if (websocket::is_upgrade(req) && req.target() == "/ws") {
      registered.reset();
      websocket::stream<tcp::socket> ws(std::move(socket));
      const Registered again(s, &ws.next_layer());
      try {
        ws.accept(req);
        run_session(s, ws);
      } catch (...) {
      }
      return;
    }
    serve_http(socket, req);
    beast::error_code ec;
    socket.shutdown(tcp::socket::shutdown_send, ec);
  } catch (const std::exception&) {
    // A malformed or abandoned request: drop this connection, keep serving
  }
}

}  // namespace

int run_view_server(const Volume& volume, const ViewServerOptions& options) {
  // Signals are taken by one thread with sigwait, not by handlers
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  ::signal(SIGPIPE, SIG_IGN);

  Spectra spectra(volume, options.threads);
  Shared s;
  s.spectra = &spectra;
  s.volume = &volume;
  s.options = options;

  boost::asio::io_context io;
  tcp::acceptor acceptor(io);
  try {
    const tcp::endpoint endpoint(boost::asio::ip::make_address(options.host),
                                 static_cast<unsigned short>(options.port));
    acceptor.open(endpoint.protocol());
    acceptor.set_option(boost::asio::socket_base::reuse_address(true));
    acceptor.bind(endpoint);
    acceptor.listen();
  } catch (const std::exception& e) {
    throw Error("cannot listen on " + options.host + ":" + std::to_string(options.port) + ": " +
                e.what());
  }
  const int port = acceptor.local_endpoint().port();
  if (options.host == "0.0.0.0" || options.host == "::")
    std::fprintf(stderr,
                 "fvr: warning: listening on all interfaces (%s): anyone who can reach "
                 "this machine can view the volume\n",
                 options.host.c_str());
  std::printf("fvr view: http://%s:%d/\n",
              options.host == "0.0.0.0" ? "127.0.0.1" : options.host.c_str(), port);
  std::fflush(stdout);

  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    s.stopping = true;
    beast::error_code ec;
    {
      // Wake the blocking accept with a connection of our own
      boost::asio::io_context wake_io;
      tcp::socket wake(wake_io);
      const auto address = options.host == "0.0.0.0" ? boost::asio::ip::make_address("127.0.0.1")
                           : options.host == "::"    ? boost::asio::ip::make_address("::1")
                                                     : boost::asio::ip::make_address(options.host);
      wake.connect(tcp::endpoint(address, static_cast<unsigned short>(port)), ec);
    }
    std::lock_guard l(s.sockets_mutex);
    for (tcp::socket* socket : s.sockets) socket->shutdown(tcp::socket::shutdown_both, ec);
  });

  struct Connection {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::list<Connection> connections;
  while (!s.stopping) {
    beast::error_code ec;
    tcp::socket socket(io);
    acceptor.accept(socket, ec);
    // Reap the connections that have ended
    for (auto it = connections.begin(); it != connections.end();)
      if (*it->done) {
        it->thread.join();
        it = connections.erase(it);
      } else {
        ++it;
      }
    if (ec) continue;
    socket.set_option(tcp::no_delay(true), ec);  // frames are two messages: no Nagle delay
    auto done = std::make_shared<std::atomic<bool>>(false);
    connections.push_back({std::thread([&s, done, sock = std::move(socket)]() mutable {
                             handle_connection(s, std::move(sock));
                             *done = true;
                           }),
                           done});
  }
  waiter.join();
  beast::error_code ec;
  acceptor.close(ec);
  for (auto& c : connections) c.thread.join();
  if (!options.quiet) std::fprintf(stderr, "fvr view: stopped\n");
  return 0;
}

}  // namespace fvr::server
