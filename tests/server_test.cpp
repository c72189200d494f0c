// fvr view's server under abuse, over loopback: malformed and oversized requests, abrupt
// disconnects, eight viewers at once with flat memory; requests from other sites (token, Host,
// Origin), security headers, listening warnings; views too large for memory, sessions that
// would keep render memory; idle, slow and too many connections, running out of descriptors;
// SIGINT stops it; as a library, it stops when asked from another thread, and viewers that vanish
// mid-frame raise no SIGPIPE.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "access.h"
#include "fvr/error.h"
#include "fvr/phantom.h"
#include "view_server.h"

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A child process running FVR_BINARY with `args`, under resource limits; stdout and stderr
// are pipes.
struct Child {
  pid_t pid = -1;
  FILE* out = nullptr;
  int err = -1;
  Child(const std::vector<std::string>& args, const std::vector<std::pair<int, rlim_t>>& limits) {
    int o[2], e[2];
    if (pipe(o) != 0 || pipe(e) != 0) return;
    pid = fork();
    if (pid == 0) {
      dup2(o[1], 1);
      dup2(e[1], 2);
      close(o[0]);
      close(e[0]);
      for (const auto& [resource, value] : limits) {
        const rlimit l{value, value};
        setrlimit(resource, &l);
      }
      std::vector<char*> argv{const_cast<char*>(FVR_BINARY)};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(FVR_BINARY, argv.data());
      _exit(127);
    }
    close(o[1]);
    close(e[1]);
    out = fdopen(o[0], "r");
    err = e[0];
  }
  ~Child() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    if (out) std::fclose(out);
    if (err >= 0) close(err);
  }
  // Everything on stderr until it closes or `seconds` pass.
  std::string read_stderr(double seconds) {
    std::string text;
    const auto t0 = Clock::now();
    for (;;) {
      const int left = static_cast<int>(1000 * (seconds - seconds_since(t0)));
      if (left <= 0) break;
      pollfd p{err, POLLIN, 0};
      if (poll(&p, 1, left) <= 0) break;
      char buf[4096];
      const ssize_t n = read(err, buf, sizeof buf);
      if (n <= 0) break;
      text.append(buf, static_cast<std::size_t>(n));
    }
    return text;
  }
  // The exit status, or -1 if it is still running after `seconds`.
  int wait(double seconds) {
    const auto t0 = Clock::now();
    do {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } while (seconds_since(t0) < seconds);
    return -1;
  }
};

// The first line a server prints: "fvr view: http://ADDRESS:PORT/?token=TOKEN".
struct UrlLine {
  std::string text;
};

// The server as a child process; its URL (address, port, token) is its first line of output.
// Or, from a UrlLine, a server this process runs itself.
struct Server {
  std::unique_ptr<Child> child;
  pid_t pid = -1;
  int port = 0;
  std::string url, host, address, token;  // host "127.0.0.1:PORT", address "127.0.0.1"

  explicit Server(const std::vector<std::string>& extra = {},
                  const std::vector<std::pair<int, rlim_t>>& limits = {},
                  const std::vector<std::string>& source = {"--phantom", "blobs", "--size-3d",
                                                            "48"}) {
    std::vector<std::string> args{"view"};
    args.insert(args.end(), source.begin(), source.end());
    for (const char* a : {"--port", "0", "--quiet", "--max-size", "512"}) args.push_back(a);
    args.insert(args.end(), extra.begin(), extra.end());
    child = std::make_unique<Child>(args, limits);
    pid = child->pid;
    char line[512] = {};
    if (!child->out || !std::fgets(line, sizeof line, child->out)) return;
    parse(line);
  }
  explicit Server(const UrlLine& line) { parse(line.text.c_str()); }
  void parse(const char* line) {
    const char* http = std::strstr(line, "http://");
    if (!http) return;
    url = std::string(http, std::strcspn(http, "\r\n"));
    host = url.substr(7, url.find('/', 7) - 7);
    const auto colon = host.rfind(':');
    address = host.substr(0, colon);
    if (address.front() == '[') address = address.substr(1, address.size() - 2);
    port = std::atoi(host.c_str() + colon + 1);
    const auto t = url.find("?token=");
    if (t != std::string::npos) token = url.substr(t + 7);
  }
  std::string page() const { return "/?token=" + token; }
  std::string ws_target() const { return "/ws?token=" + token; }
  std::string origin() const { return "http://" + host; }

  long status_field(const std::string& field) const {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string key;
    long value = 0;
    while (in >> key)
      if (key == field) return in >> value, value;
    return 0;
  }
  long rss_kib() const { return status_field("VmRSS:"); }
  long threads() const { return status_field("Threads:"); }
  long open_files() const {
    long n = 0;
    std::error_code ec;
    for (auto it = std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec);
         !ec && it != std::filesystem::directory_iterator(); ++it)
      ++n;
    return n;
  }
  double cpu_seconds() const {
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    std::string stat((std::istreambuf_iterator<char>(in)), {});
    std::istringstream fields(stat.substr(stat.rfind(')') + 2));
    std::string f;
    double ticks = 0;
    for (int i = 3; i <= 15 && fields >> f; ++i)
      if (i >= 14) ticks += std::stod(f);  // utime, stime
    return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  bool alive() const { return child->pid > 0 && kill(pid, 0) == 0 && child->wait(0) == -1; }
  // Stops with SIGINT; returns the exit status, or -1 if it did not stop within `seconds`.
  int interrupt(int seconds) {
    kill(pid, SIGINT);
    return child->wait(seconds);
  }
};

tcp::endpoint endpoint(const std::string& address, int port) {
  return {boost::asio::ip::make_address(address), static_cast<unsigned short>(port)};
}

// One HTTP request with a deadline; nothing when it fails or times out. `host`: the Host
// header, none when empty.
struct Fetch {
  http::verb method = http::verb::get;
  std::string target = "/";
  std::optional<std::string> host = std::nullopt;  // default: the server's own
  std::vector<std::pair<std::string, std::string>> fields = {};
  double timeout = 5;
};
std::optional<http::response<http::string_body>> fetch(const Server& s, const Fetch& f) {
  boost::asio::io_context io;
  beast::tcp_stream stream(io);
  http::request<http::string_body> req(f.method, f.target, 11);
  const std::string host = f.host.value_or(s.host);
  if (!host.empty()) req.set(http::field::host, host);
  for (const auto& [name, value] : f.fields) req.set(name, value);
  if (f.method == http::verb::post) req.body() = "x";
  req.prepare_payload();
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  beast::error_code result = boost::asio::error::timed_out;
  stream.expires_after(std::chrono::milliseconds(static_cast<long>(f.timeout * 1000)));
  stream.async_connect(endpoint(s.address, s.port), [&](beast::error_code ec) {
    if (ec) return void(result = ec);
    http::async_write(stream, req, [&](beast::error_code ec, std::size_t) {
      if (ec) return void(result = ec);
      http::async_read(stream, buffer, res,
                       [&](beast::error_code ec, std::size_t) { result = ec; });
    });
  });
  io.run();
  if (result) return std::nullopt;
  return res;
}

int status(const Server& s, const std::string& target, std::optional<std::string> host = {}) {
  const auto res = fetch(s, {http::verb::get, target, std::move(host)});
  return res ? res->result_int() : -1;
}

// A WebSocket handshake: where to, from which page.
struct Upgrade {
  // Default: the server's own; "" omits the header
  std::optional<std::string> host = std::nullopt, target = std::nullopt, origin = std::nullopt;
};

struct Client {
  boost::asio::io_context io;
  websocket::stream<tcp::socket> ws{io};
  websocket::response_type response;
  beast::error_code handshake_error;
  json info;

  explicit Client(const Server& s, const Upgrade& u = {}) {
    ws.next_layer().connect(endpoint(s.address, s.port));
    const std::string origin = u.origin.value_or(s.origin());
    if (!origin.empty())
      ws.set_option(websocket::stream_base::decorator(
          [origin](websocket::request_type& r) { r.set(http::field::origin, origin); }));
    ws.handshake(response, u.host.value_or(s.host), u.target.value_or(s.ws_target()),
                 handshake_error);
    if (!handshake_error) info = json::parse(read_text());
  }
  int status() const { return response.result_int(); }
  std::string read_text() {
    beast::flat_buffer b;
    ws.read(b);
    return beast::buffers_to_string(b.data());
  }
  void send(const json& j) {
    ws.text(true);
    ws.write(boost::asio::buffer(j.dump()));
  }
  json render(long id, double angle, int size, double pixel_spacing = 1.0) {
    const double a = angle * M_PI / 180;
    return {{"type", "render"},
            {"id", id},
            {"direction", {std::sin(a), std::cos(a), 0.2}},
            {"up", {0, 0, 1}},
            {"center", info["center"]},
            {"width", size},
            {"height", size},
            {"pixel_spacing", pixel_spacing},
            {"level", id % 2},
            {"window", "auto"}};
  }
  // Reads until a frame header and its pixels; returns the header.
  json frame() {
    for (;;) {
      json j = json::parse(read_text());
      if (j["type"] == "error") return j;
      if (j["type"] == "frame") {
        beast::flat_buffer b;
        ws.read(b);
        j["bytes"] = b.size();
        return j;
      }
    }
  }
};

// A raw TCP connection that sends what it is told and reports when the server closes it.
struct Raw {
  boost::asio::io_context io;
  tcp::socket socket{io};
  explicit Raw(const Server& s) { socket.connect(endpoint(s.address, s.port)); }
  void send(const std::string& bytes) {
    beast::error_code ec;
    boost::asio::write(socket, boost::asio::buffer(bytes), ec);
  }
  // True when the server has closed the connection (or reset it) within `wait_ms`.
  bool closed_by_server(int wait_ms = 0) {
    pollfd p{socket.native_handle(), POLLRDHUP, 0};
    return poll(&p, 1, wait_ms) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR));
  }
};

}  // namespace

TEST(Server, SurvivesAbuseAndSharesRendering) {
  Server server;
  ASSERT_GT(server.port, 0) << "the server did not report its port";
  ASSERT_EQ(status(server, server.page()), 200);
  EXPECT_EQ(status(server, "/app.js"), 200);
  EXPECT_EQ(status(server, "/../../etc/passwd"), 404);  // nothing else is ever read
  EXPECT_EQ(status(server, "/etc/passwd"), 404);

  // Malformed and oversized HTTP
  for (const std::string& junk : {std::string("\x01\x02garbage\r\n\r\n"),
                                  "GET / HTTP/1.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n"}) {
    Raw r(server);
    r.send(junk);
    beast::error_code ec;
    r.socket.shutdown(tcp::socket::shutdown_both, ec);
  }
  EXPECT_EQ(status(server, server.page()), 200);

  // Malformed and oversized WebSocket requests get errors; the session and server go on
  {
    Client c(server);
    EXPECT_EQ(c.info["type"], "info");
    c.ws.text(true);
    c.ws.write(boost::asio::buffer(std::string("{not json")));
    EXPECT_EQ(json::parse(c.read_text())["type"], "error");
    json big = c.render(1, 0, 100000);
    c.send(big);
    const json e = json::parse(c.read_text());
    EXPECT_EQ(e["type"], "error");
    EXPECT_NE(e["message"].get<std::string>().find("out of range"), std::string::npos);
    json nan_dir = c.render(2, 0, 64);
    nan_dir["direction"] = {0, 0, 0};
    c.send(nan_dir);
    EXPECT_EQ(json::parse(c.read_text())["type"], "error");
    json cue = c.render(4, 0, 64);
    cue["depth_cue"] = 1.5;
    c.send(cue);
    EXPECT_EQ(json::parse(c.read_text())["type"], "error");
    json shade = c.render(5, 0, 64);
    shade["shade"] = "0,0,0";
    c.send(shade);
    const json s = json::parse(c.read_text());
    EXPECT_EQ(s["type"], "error");
    EXPECT_NE(s["message"].get<std::string>().find("zero"), std::string::npos);
    c.send(c.render(3, 10, 64));
    const json f = c.frame();
    EXPECT_EQ(f["type"], "frame");
    EXPECT_EQ(f["bytes"], 64 * 64);
  }
  {
    Client c(server);  // a message over the size limit closes only this session
    c.ws.text(true);
    beast::error_code ec;
    c.ws.write(boost::asio::buffer(std::string(200000, ' ')), ec);
    beast::flat_buffer b;
    c.ws.read(b, ec);
    EXPECT_TRUE(ec);
  }
  // Abrupt disconnects mid-render
  for (int i = 0; i < 20; ++i) {
    Client c(server);
    c.send(c.render(i, i, 256));
    beast::error_code ec;
    c.ws.next_layer().shutdown(tcp::socket::shutdown_both, ec);
    c.ws.next_layer().close(ec);
  }
  EXPECT_EQ(status(server, server.page()), 200);

  // Eight viewers at once for 30 s; every one keeps getting frames
  const auto until = Clock::now() + std::chrono::seconds(30);
  std::atomic<long> frames{0}, failures{0};
  long rss_early = 0;
  std::vector<std::thread> viewers;
  for (int v = 0; v < 8; ++v)
    viewers.emplace_back([&, v] {
      try {
        Client c(server);
        long id = 0, got = 0;
        while (Clock::now() < until) {
          // A burst of requests: only the newest is rendered, stale ones are skipped
          for (int k = 0; k < 3; ++k) {
            ++id;
            c.send(c.render(id, 7.0 * id + v, 128 + 32 * (v % 3)));
          }
          const json f = c.frame();
          if (f["type"] != "frame")
            ++failures;
          else
            ++got;
          while (f["id"].get<long>() < id) {
            const json g = c.frame();
            if (g["type"] != "frame") break;
            if (g["id"].get<long>() >= id) break;
          }
        }
        frames += got;
        if (got == 0) ++failures;
      } catch (const std::exception&) {
        ++failures;
      }
    });
  std::this_thread::sleep_for(std::chrono::seconds(8));
  rss_early = server.rss_kib();
  for (auto& t : viewers) t.join();
  const long rss_late = server.rss_kib();
  EXPECT_EQ(failures, 0);
  EXPECT_GT(frames, 8 * 10);
  EXPECT_LT(rss_late, rss_early * 1.15 + 4096) << "memory grew from " << rss_early << " KiB";
  EXPECT_EQ(status(server, server.page()), 200);
  RecordProperty("frames", std::to_string(frames.load()));

  // A clean stop on SIGINT
  EXPECT_EQ(server.interrupt(5), 0);
}

// --- Other sites: the token, Host and Origin ---------------------------------------------

TEST(Server, PageNeedsTheTokenAndTheServersOwnHost) {
  Server server;
  ASSERT_GT(server.port, 0);
  ASSERT_EQ(server.token.size(), 32u) << "no 128-bit token in " << server.url;
  EXPECT_EQ(server.token.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(status(server, server.page()), 200);
  EXPECT_EQ(status(server, "/"), 403);
  EXPECT_EQ(status(server, "/index.html"), 403);
  EXPECT_EQ(status(server, "/?token="), 403);
  std::string wrong = server.token;
  wrong.back() = wrong.back() == '0' ? '1' : '0';
  EXPECT_EQ(status(server, "/?token=" + wrong), 403);
  EXPECT_EQ(status(server, "/?token=" + server.token + "0"), 403);
  EXPECT_EQ(status(server, "/?other=1&token=" + server.token), 200);

  // DNS rebinding: the right token, a foreign Host
  const std::string port = ":" + std::to_string(server.port);
  EXPECT_EQ(status(server, server.page(), "attacker.example" + port), 403);
  EXPECT_EQ(status(server, server.page(), "attacker.example"), 403);
  EXPECT_EQ(status(server, server.page(), "127.0.0.1"), 403);  // the port is part of it
  EXPECT_EQ(status(server, server.page(), "127.0.0.1:1"), 403);
  EXPECT_EQ(status(server, server.page(), ""), 403);
  EXPECT_EQ(status(server, "/app.js", "attacker.example" + port), 403);
  EXPECT_EQ(status(server, server.page(), "localhost" + port), 200);
  EXPECT_EQ(status(server, server.page(), "[::1]" + port), 200);
  EXPECT_EQ(status(server, server.page(), "LOCALHOST" + port), 200);

  // Another server, another token
  Server other;
  ASSERT_GT(other.port, 0);
  EXPECT_NE(other.token, server.token);
  EXPECT_EQ(status(other, "/?token=" + server.token), 403);
}

TEST(Server, WebSocketOnlyFromTheServersOwnPage) {
  Server server;
  ASSERT_GT(server.port, 0);
  {
    Client c(server);
    ASSERT_FALSE(c.handshake_error) << c.handshake_error.message();
    EXPECT_EQ(c.status(), 101);
    EXPECT_EQ(c.info["type"], "info");
  }
  {
    Client c(server, {.origin = "http://localhost:" + std::to_string(server.port)});
    EXPECT_EQ(c.status(), 101);  // the same server by another of its names
  }
  const std::string port = std::to_string(server.port);
  const std::vector<std::pair<std::string, Upgrade>> refused{
      {"a page of another site", {.origin = "http://evil.example"}},
      {"Origin: null", {.origin = "null"}},
      {"no Origin", {.origin = ""}},
      {"https origin", {.origin = "https://127.0.0.1:" + port}},
      {"another port", {.origin = "http://127.0.0.1:1"}},
      {"a suffix", {.origin = "http://127.0.0.1:" + port + ".evil.example"}},
      {"a foreign Host (DNS rebinding)", {.host = "attacker.example:" + port}},
      {"no token", {.target = "/ws"}},
      {"a wrong token", {.target = "/ws?token=00000000000000000000000000000000"}},
  };
  for (const auto& [what, u] : refused) {
    Fetch f{.target = u.target.value_or(server.ws_target()), .host = u.host};
    f.fields = {{"Connection", "Upgrade"},
                {"Upgrade", "websocket"},
                {"Sec-WebSocket-Version", "13"},
                {"Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="}};
    const std::string origin = u.origin.value_or(server.origin());
    if (!origin.empty()) f.fields.emplace_back("Origin", origin);
    const auto res = fetch(server, f);
    ASSERT_TRUE(res) << what;
    EXPECT_EQ(res->result_int(), 403) << what;
    EXPECT_EQ(res->body().find("info"), std::string::npos) << what;
  }
  {
    Client c(server, {.origin = "http://evil.example"});  // as a client library sees it
    EXPECT_TRUE(c.handshake_error);
    EXPECT_TRUE(c.info.is_null());
  }
  EXPECT_EQ(status(server, server.ws_target()), 400);  // not an upgrade
}

TEST(Server, SecurityHeaders) {
  Server server;
  ASSERT_GT(server.port, 0);
  const auto page = fetch(server, {.target = server.page()});
  ASSERT_TRUE(page);
  EXPECT_EQ((*page)["X-Content-Type-Options"], "nosniff");
  const std::string csp((*page)["Content-Security-Policy"]);
  EXPECT_NE(csp.find("frame-ancestors 'none'"), std::string::npos) << csp;
  EXPECT_NE(csp.find("script-src 'self'"), std::string::npos) << csp;
  EXPECT_EQ((*page)[http::field::content_type], "text/html; charset=utf-8");
  const auto js = fetch(server, {.target = "/app.js"});
  ASSERT_TRUE(js);
  EXPECT_EQ((*js)["X-Content-Type-Options"], "nosniff");
  for (const auto& [f, code] :
       std::vector<std::pair<Fetch, int>>{{{.target = "/nothing"}, 404},
                                          {{.target = "/"}, 403},
                                          {{.target = server.page(), .host = "evil.example"}, 403},
                                          {{.target = server.ws_target()}, 400},
                                          {{.method = http::verb::post}, 405},
                                          {{.method = http::verb::delete_}, 405}}) {
    const auto res = fetch(server, f);
    ASSERT_TRUE(res) << f.target;
    EXPECT_EQ(res->result_int(), code) << f.target;
    EXPECT_EQ((*res)[http::field::content_type], "text/plain; charset=utf-8") << code;
    EXPECT_EQ((*res)["X-Content-Type-Options"], "nosniff") << code;
    EXPECT_NE(std::string((*res)["Content-Security-Policy"]).find("frame-ancestors 'none'"),
              std::string::npos)
        << code;
    if (code == 405) {
      EXPECT_EQ((*res)[http::field::allow], "GET");
    }
  }
}

// --- What the page is told --------------------------------------------------------------

TEST(Server, LabelsAFilesVolumeNotAPhantomAndNamesItsSourceExactly) {
  // A phantom has no patient directions; its --hu and --nan-as numbers come back exact
  {
    Server server({"--hu", "--mu-water", "0.01234567890123", "--nan-as", "1e-09"});
    ASSERT_GT(server.port, 0);
    Client c(server);
    EXPECT_EQ(c.info["labels"], false);
    const std::string source = c.info["source"];
    EXPECT_NE(source.find("--phantom blobs --size-3d 48"), std::string::npos) << source;
    EXPECT_NE(source.find("--hu --mu-water 0.01234567890123"), std::string::npos) << source;
    EXPECT_NE(source.find("--nan-as 1e-09"), std::string::npos) << source;
  }
  // A volume file is a patient's (LPS), whatever its name says
  const std::string dir = testing::TempDir();
  const std::string file = dir + "/fvr-server-test---phantom.nrrd";
  {
    std::ofstream out(file, std::ios::binary);
    out << "NRRD0004\ntype: float\ndimension: 3\nsizes: 16 16 16\nspacings: 1 1 1\n"
           "encoding: raw\nendian: little\n\n";
    for (int i = 0; i < 16 * 16 * 16; ++i) {
      const float v = static_cast<float>(i % 7);
      out.write(reinterpret_cast<const char*>(&v), sizeof v);
    }
  }
  Server server({}, {}, {file});
  ASSERT_GT(server.port, 0);
  Client c(server);
  EXPECT_EQ(c.info["labels"], true);
  EXPECT_NE(c.info["source"].get<std::string>().find(file), std::string::npos);
  EXPECT_EQ(server.interrupt(5), 0);
  std::remove(file.c_str());
}

// --- Listening addresses -----------------------------------------------------------------

TEST(Server, EveryNonLoopbackAddressIsExposed) {
  namespace ip = boost::asio::ip;
  for (const char* a :
       {"0.0.0.0", "::", "::0", "0:0::0", "0000:0000::", "::ffff:0.0.0.0", "192.168.1.10",
        "10.0.0.1", "198.51.100.7", "fe80::1", "2001:db8::1", "::ffff:192.168.1.10"})
    EXPECT_NE(fvr::server::exposure(ip::make_address(a)), "") << a;
  for (const char* a : {"127.0.0.1", "127.0.0.53", "::1", "0:0:0:0:0:0:0:1", "::ffff:127.0.0.1"})
    EXPECT_EQ(fvr::server::exposure(ip::make_address(a)), "") << a;
  EXPECT_EQ(fvr::server::url_host(ip::make_address("::1")), "[::1]");
  EXPECT_EQ(fvr::server::url_host(ip::make_address("::ffff:127.0.0.1")), "127.0.0.1");
  EXPECT_EQ(fvr::server::url_host(ip::make_address("::0")), "[::]");
  EXPECT_EQ(fvr::server::reachable_address(ip::make_address("0:0::0")).to_string(), "::1");
  EXPECT_EQ(fvr::server::reachable_address(ip::make_address("0.0.0.0")).to_string(), "127.0.0.1");
  EXPECT_THROW(fvr::server::parse_listen_address("localhost"), fvr::UsageError);

  const fvr::server::HostPolicy any(ip::make_address("::"), 80),
      lan(ip::make_address("10.1.2.3"), 8080);
  const auto lo = ip::make_address("127.0.0.1"), at_lan = ip::make_address("10.1.2.3");
  EXPECT_TRUE(any.host_allowed("127.0.0.1", lo));        // port 80 goes without
  EXPECT_TRUE(any.host_allowed("10.1.2.3:80", at_lan));  // the address it was reached at
  EXPECT_FALSE(any.host_allowed("10.1.2.3:80", lo));
  EXPECT_FALSE(any.host_allowed("[::]:80", lo));
  EXPECT_TRUE(lan.host_allowed("10.1.2.3:8080", lo));
  EXPECT_FALSE(lan.host_allowed("10.1.2.3", lo));
  EXPECT_TRUE(lan.origin_allowed("http://10.1.2.3:8080", lo));
  EXPECT_FALSE(lan.origin_allowed("http://10.1.2.3:8080/", lo));
  EXPECT_FALSE(lan.origin_allowed("http://", lo));
  EXPECT_TRUE(fvr::server::same_secret("abc", "abc"));
  EXPECT_FALSE(fvr::server::same_secret("abc", "abd"));
  EXPECT_FALSE(fvr::server::same_secret("abc", "abcd"));
  EXPECT_EQ(fvr::server::query_value("/ws?a=1&token=xy", "token").value_or("-"), "xy");
  EXPECT_FALSE(fvr::server::query_value("/ws?tokens=xy", "token"));
  EXPECT_FALSE(fvr::server::query_value("/ws", "token"));
}

TEST(Server, WarnsForANonLoopbackHostAndBracketsIPv6) {
  // An address of no interface here (TEST-NET-2): the warning, then the bind fails
  {
    Child c({"view", "--phantom", "blobs", "--size-3d", "48", "--port", "0", "--quiet", "--host",
             "198.51.100.7"},
            {});
    const std::string err = c.read_stderr(20);
    EXPECT_NE(err.find("warning: listening on 198.51.100.7, which is not a loopback address"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find("cannot listen on 198.51.100.7"), std::string::npos) << err;
    EXPECT_EQ(c.wait(5), 1);
  }
  {
    Child c({"view", "--phantom", "blobs", "--size-3d", "48", "--host", "localhost"}, {});
    EXPECT_NE(c.read_stderr(20).find("not an IP address"), std::string::npos);
    EXPECT_EQ(c.wait(5), 2);
  }
  // IPv6 loopback: no warning, a bracketed URL that works
  Server v6({"--host", "::1"});
  ASSERT_GT(v6.port, 0) << v6.url;
  EXPECT_EQ(v6.url.rfind("http://[::1]:" + std::to_string(v6.port) + "/?token=", 0), 0) << v6.url;
  EXPECT_EQ(status(v6, v6.page()), 200);
  Client c(v6);
  EXPECT_EQ(c.status(), 101);
  EXPECT_EQ(v6.interrupt(5), 0);
  EXPECT_EQ(v6.child->read_stderr(1), "");
}

// --- Memory ------------------------------------------------------------------------------

TEST(Server, RefusesAViewTooLargeForMemoryAtOnce) {
  // The lattice: its slice's period holds the projection (the Gauss rule's nodes follow the
  // image, so no request within --max-size takes terabytes)
  Server server({"--quadrature", "lattice"});
  ASSERT_GT(server.port, 0);
  Client a(server), b(server);
  const auto budget = a.info["memory_budget"].get<double>();
  EXPECT_GT(budget, 0);
  EXPECT_LE(budget, 1024.0 * 1024 * 1024);
  // A pixel spacing inside the accepted range whose slice would take terabytes
  const auto t0 = Clock::now();
  a.send(a.render(1, 30, 256, 1e-6));
  b.send(b.render(2, 40, 256));
  const json e = a.frame();
  const double refused = seconds_since(t0);
  const json f = b.frame();
  const double other = seconds_since(t0);
  EXPECT_EQ(e["type"], "error");
  const std::string message = e.value("message", "");
  EXPECT_NE(message.find("memory"), std::string::npos) << message;
  EXPECT_LT(refused, 2.0) << message;
  EXPECT_EQ(f["type"], "frame");
  EXPECT_LT(other, 2.0);
  EXPECT_LT(server.rss_kib(), 512 * 1024);
  RecordProperty("refused_after_ms", std::to_string(std::lround(1000 * refused)));
  // The session goes on
  a.send(a.render(3, 50, 128));
  EXPECT_EQ(a.frame()["type"], "frame");
}

TEST(Server, SessionsDoNotKeepRenderMemory) {
  // Sessions wait their turn without reading: a long idle timeout keeps them
  Server server({"--idle-timeout", "120"});
  ASSERT_GT(server.port, 0);
  const long rss_start = server.rss_kib();
  // Each view's slice takes about 300 MB (a 6144-point period for a 48-voxel volume at pixel
  // spacing 0.0157): within the budget, but three kept at once would be 0.9 GB
  std::vector<std::unique_ptr<Client>> sessions;
  for (int i = 0; i < 3; ++i) sessions.push_back(std::make_unique<Client>(server));
  if (sessions[0]->info["memory_budget"].get<double>() < 400e6)
    GTEST_SKIP() << "the default budget is below one view of this test";
  double render_ms = 0;
  for (int i = 0; i < 3; ++i) {
    auto& c = *sessions[i];
    c.send(c.render(i + 1, 20 * i, 256, 0.0157));
    const json f = c.frame();
    EXPECT_EQ(f["type"], "frame") << f.dump();
    render_ms = std::max(render_ms, f.value("ms", 0.0));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long rss = server.rss_kib();
  RecordProperty("rss_start_kib", std::to_string(rss_start));
  RecordProperty("rss_after_three_sessions_kib", std::to_string(rss));
  RecordProperty("slowest_render_ms", std::to_string(std::lround(render_ms)));
  EXPECT_LT(rss, rss_start + 256 * 1024)
      << "three sessions hold " << (rss - rss_start) / 1024 << " MiB after their renders";
  for (auto& c : sessions) {  // still served
    c->send(c->render(9, 5, 64));
    EXPECT_EQ(c->frame()["type"], "frame");
  }
}

// --- Connections -------------------------------------------------------------------------

TEST(Server, ClosesIdleAndSlowConnectionsAndServesMeanwhile) {
  Server server({"--idle-timeout", "1"});
  ASSERT_GT(server.port, 0);
  EXPECT_EQ(status(server, server.page()), 200);
  const long files_before = server.open_files(), threads_before = server.threads();
  const auto t0 = Clock::now();
  std::vector<std::unique_ptr<Raw>> idle;
  for (int i = 0; i < 100; ++i) idle.push_back(std::make_unique<Raw>(server));
  Raw headers(server), trickle(server);
  headers.send("GET " + server.page() + " HTTP/1.1\r\nHost: " + server.host + "\r\n");
  Client viewer(server);
  ASSERT_EQ(viewer.status(), 101);

  // A normal client is answered at once; no thread per connection
  const auto t1 = Clock::now();
  EXPECT_EQ(status(server, server.page()), 200);
  EXPECT_LT(seconds_since(t1), 0.5);
  EXPECT_LE(server.threads(), threads_before) << "threads grew with the connections";
  EXPECT_LE(server.open_files(), files_before + 32 + 4) << "more connections than the cap";

  viewer.send(viewer.render(1, 0, 64));
  EXPECT_EQ(viewer.frame()["type"], "frame");

  // The idle, slow and trickling ones are closed once their time is up
  const std::string request = "GET " + server.page() + " HTTP/1.1\r\nHost: " + server.host;
  std::size_t sent = 0;
  while (seconds_since(t0) < 3 && !trickle.closed_by_server(150))
    if (sent < request.size()) trickle.send(request.substr(sent++, 1));
  const double trickle_closed = seconds_since(t0);
  EXPECT_LT(trickle_closed, 2.5) << "a request trickling in kept its connection";
  EXPECT_GT(trickle_closed, 0.9);
  long open = 0;
  for (auto& r : idle)
    open += !r->closed_by_server(std::max(0, 2500 - static_cast<int>(1000 * seconds_since(t0))));
  EXPECT_EQ(open, 0) << "idle connections still open after " << seconds_since(t0) << " s";
  EXPECT_TRUE(headers.closed_by_server(500)) << "incomplete headers kept their connection";
  RecordProperty("trickle_closed_after_ms", std::to_string(std::lround(1000 * trickle_closed)));

  idle.clear();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_LE(server.open_files(), files_before + 2);
  EXPECT_EQ(status(server, server.page()), 200);
}

TEST(Server, ClosesAViewerThatStopsAnswering) {
  Server server({"--idle-timeout", "1"});
  ASSERT_GT(server.port, 0);
  Client quiet(server), silent(server);
  ASSERT_EQ(quiet.status(), 101);
  ASSERT_EQ(silent.status(), 101);
  // `quiet` reads (and so answers pings) without sending anything; `silent` reads nothing
  std::atomic<int> pings{0};
  std::atomic<bool> quiet_failed{false};
  quiet.ws.control_callback([&](websocket::frame_type kind, beast::string_view) {
    if (kind == websocket::frame_type::ping) ++pings;
  });
  std::thread reader([&] {
    beast::flat_buffer b;
    beast::error_code ec;
    quiet.ws.read(b, ec);
    if (ec && ec != boost::asio::error::operation_aborted &&
        ec != boost::asio::error::bad_descriptor)
      quiet_failed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  EXPECT_GE(pings.load(), 2);
  EXPECT_FALSE(quiet_failed) << "a viewer answering pings was closed";
  // The one that answered nothing was closed
  pollfd p{silent.ws.next_layer().native_handle(), POLLRDHUP, 0};
  EXPECT_TRUE(poll(&p, 1, 500) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR)))
      << "a viewer that answered no ping is still connected";
  beast::error_code ignored;
  quiet.ws.next_layer().shutdown(tcp::socket::shutdown_both, ignored);
  reader.join();
}

TEST(Server, BacksOffWhenOutOfDescriptors) {
  Server server({}, {{RLIMIT_NOFILE, 24}});
  ASSERT_GT(server.port, 0);
  std::vector<std::unique_ptr<Raw>> held;
  for (int i = 0; i < 40; ++i) held.push_back(std::make_unique<Raw>(server));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double cpu0 = server.cpu_seconds();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double cpu = server.cpu_seconds() - cpu0;
  RecordProperty("cpu_ms_in_2s", std::to_string(std::lround(1000 * cpu)));
  EXPECT_LT(cpu, 0.3) << "the server spins when out of descriptors";
  EXPECT_TRUE(server.alive());
  EXPECT_EQ(status(server, server.page()), 200);  // the oldest waiting connection gave way
  held.clear();
  EXPECT_EQ(status(server, server.page()), 200);
}

// --- The server as a library -------------------------------------------------------------

namespace {

// Runs the server on a thread of this process until `stop`; its URL line is read from its
// stdout through a pipe (fd 1 is the pipe only until that line is read).
struct InProcess {
  std::atomic<int> status{-1};
  std::thread thread;
  std::string line;

  InProcess(const fvr::Volume& volume, const fvr::server::ViewServerOptions& options,
            std::stop_token stop) {
    int fds[2];
    if (pipe(fds) != 0) return;
    std::fflush(stdout);
    const int saved = dup(1);
    dup2(fds[1], 1);
    close(fds[1]);
    thread = std::thread([this, &volume, options, stop] {
      try {
        status = fvr::server::run_view_server(volume, options, stop);
      } catch (const std::exception& e) {
        std::printf("failed: %s\n", e.what());
        std::fflush(stdout);
        status = 1000;
      }
    });
    FILE* out = fdopen(fds[0], "r");
    char text[512] = {};
    if (out && std::fgets(text, sizeof text, out)) line = text;
    std::fflush(stdout);
    dup2(saved, 1);
    close(saved);
    if (out) std::fclose(out);
  }
  // Seconds until the server returned, or -1 after `seconds`.
  double wait(double seconds) {
    const auto t0 = Clock::now();
    while (status == -1 && seconds_since(t0) < seconds)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return status == -1 ? -1 : seconds_since(t0);
  }
  ~InProcess() {
    if (thread.joinable()) thread.join();
  }
};

}  // namespace

TEST(Server, AsALibraryStopsWhenAskedAndRaisesNoSigpipe) {
  // SIGPIPE keeps its default action in this process: a write that raised it would end the test
  std::signal(SIGPIPE, SIG_DFL);
  const fvr::Volume volume = fvr::blob_phantom(32);
  fvr::server::ViewServerOptions options;
  options.port = 0;
  options.quiet = true;
  options.max_size = 1024;
  std::stop_source stop;
  InProcess run(volume, options, stop.get_token());
  const Server server(UrlLine{run.line});
  ASSERT_GT(server.port, 0) << "no URL: " << run.line;

  // Viewers that vanish while their 1024 x 1024 frames are written: a reset instead of a close
  for (int i = 0; i < 12; ++i) {
    Client c(server);
    ASSERT_EQ(c.status(), 101);
    c.send(c.render(i + 1, 15 * i, 1024));
    if (i % 2) c.read_text();  // the header came: the pixels are being written
    const linger reset{1, 0};
    setsockopt(c.ws.next_layer().native_handle(), SOL_SOCKET, SO_LINGER, &reset, sizeof reset);
    beast::error_code ec;
    c.ws.next_layer().close(ec);
  }
  {
    Client c(server);
    c.send(c.render(100, 33, 256));
    const json f = c.frame();
    EXPECT_EQ(f["type"], "frame");
    EXPECT_EQ(f["bytes"], 256 * 256);
    EXPECT_EQ(status(server, server.page()), 200);
  }

  // Asked from another thread, with a viewer still connected: it closes everything and returns
  Client viewer(server);
  ASSERT_EQ(viewer.status(), 101);
  std::thread([&] { stop.request_stop(); }).join();
  const double stopped = run.wait(5);
  EXPECT_GE(stopped, 0) << "still serving 5 s after the stop request";
  EXPECT_LT(stopped, 1.0);
  EXPECT_EQ(run.status, 0);
  beast::flat_buffer b;
  beast::error_code ec;
  viewer.ws.read(b, ec);
  EXPECT_TRUE(ec) << "the viewer's connection outlived the server";
  RecordProperty("stop_ms", std::to_string(std::lround(1000 * stopped)));
}

TEST(Server, AsALibraryStopsAtOnceWhenAskedBeforeItServes) {
  const fvr::Volume volume = fvr::blob_phantom(32);
  fvr::server::ViewServerOptions options;
  options.port = 0;
  options.quiet = true;
  std::stop_source stop;
  stop.request_stop();
  const auto t0 = Clock::now();
  InProcess run(volume, options, stop.get_token());
  EXPECT_NE(run.line.find("http://127.0.0.1:"), std::string::npos) << run.line;
  EXPECT_GE(run.wait(5), 0);
  EXPECT_EQ(run.status, 0);
  EXPECT_LT(seconds_since(t0), 5.0);
}
