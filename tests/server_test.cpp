// fvr view's server under abuse: malformed and oversized requests, abrupt disconnects, eight
// viewers at once for a minute; it keeps answering, its memory stays flat, SIGINT stops it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;
using json = nlohmann::json;

namespace {

// The server as a child process; its port is read from its first line of output.
struct Server {
  pid_t pid = -1;
  int port = 0;
  Server() {
    int out[2];
    if (pipe(out) != 0) return;
    pid = fork();
    if (pid == 0) {
      dup2(out[1], 1);
      close(out[0]);
      execl(FVR_BINARY, FVR_BINARY, "view", "--phantom", "blobs", "--size-3d", "48", "--port", "0",
            "--quiet", "--max-size", "512", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(out[1]);
    FILE* f = fdopen(out[0], "r");
    char line[256] = {};
    if (std::fgets(line, sizeof line, f)) std::sscanf(std::strrchr(line, ':') + 1, "%d", &port);
    std::fclose(f);
  }
  ~Server() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
  long rss_kib() const {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string key;
    long value = 0;
    while (in >> key)
      if (key == "VmRSS:") return in >> value, value;
    return 0;
  }
  // Stops with SIGINT; returns the exit status, or -1 if it did not stop within `seconds`.
  int interrupt(int seconds) {
    kill(pid, SIGINT);
    for (int i = 0; i < seconds * 20; ++i) {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return -1;
  }
};

int http_get(int port, const std::string& target) {
  boost::asio::io_context io;
  tcp::socket socket(io);
  socket.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "localhost");
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  return res.result_int();
}

struct Client {
  boost::asio::io_context io;
  websocket::stream<tcp::socket> ws{io};
  json info;
  explicit Client(int port) {
    ws.next_layer().connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
    ws.handshake("localhost", "/ws");
    info = json::parse(read_text());
  }
  std::string read_text() {
    beast::flat_buffer b;
    ws.read(b);
    return beast::buffers_to_string(b.data());
  }
  void send(const json& j) {
    ws.text(true);
    ws.write(boost::asio::buffer(j.dump()));
  }
  json render(long id, double angle, int size) {
    const double a = angle * M_PI / 180;
    return {{"type", "render"},
            {"id", id},
            {"direction", {std::sin(a), std::cos(a), 0.2}},
            {"up", {0, 0, 1}},
            {"center", info["center"]},
            {"width", size},
            {"height", size},
            {"pixel_spacing", 1.0},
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

}  // namespace

TEST(Server, SurvivesAbuseAndSharesRendering) {
  Server server;
  ASSERT_GT(server.port, 0) << "the server did not report its port";
  ASSERT_EQ(http_get(server.port, "/"), 200);
  EXPECT_EQ(http_get(server.port, "/app.js"), 200);
  EXPECT_EQ(http_get(server.port, "/../../etc/passwd"), 404);  // nothing else is ever read
  EXPECT_EQ(http_get(server.port, "/etc/passwd"), 404);

  // Malformed and oversized HTTP
  for (const std::string& junk : {std::string("\x01\x02garbage\r\n\r\n"),
                                  "GET / HTTP/1.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n"}) {
    boost::asio::io_context io;
    tcp::socket s(io);
    s.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), server.port));
    boost::asio::write(s, boost::asio::buffer(junk));
    beast::error_code ec;
    s.shutdown(tcp::socket::shutdown_both, ec);
  }
  EXPECT_EQ(http_get(server.port, "/"), 200);

  // Malformed and oversized WebSocket requests get errors; the session and server go on
  {
    Client c(server.port);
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
    c.send(c.render(3, 10, 64));
    const json f = c.frame();
    EXPECT_EQ(f["type"], "frame");
    EXPECT_EQ(f["bytes"], 64 * 64);
  }
  {
    Client c(server.port);  // a message over the size limit closes only this session
    c.ws.text(true);
    beast::error_code ec;
    c.ws.write(boost::asio::buffer(std::string(200000, ' ')), ec);
    beast::flat_buffer b;
    c.ws.read(b, ec);
    EXPECT_TRUE(ec);
  }
  // Abrupt disconnects mid-render
  for (int i = 0; i < 20; ++i) {
    Client c(server.port);
    c.send(c.render(i, i, 256));
    beast::error_code ec;
    c.ws.next_layer().shutdown(tcp::socket::shutdown_both, ec);
    c.ws.next_layer().close(ec);
  }
  EXPECT_EQ(http_get(server.port, "/"), 200);

  // Eight viewers at once for a minute; every one keeps getting frames
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::atomic<long> frames{0}, failures{0};
  long rss_early = 0;
  std::vector<std::thread> viewers;
  for (int v = 0; v < 8; ++v)
    viewers.emplace_back([&, v] {
      try {
        Client c(server.port);
        long id = 0, got = 0;
        while (std::chrono::steady_clock::now() < until) {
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
  std::this_thread::sleep_for(std::chrono::seconds(10));
  rss_early = server.rss_kib();
  for (auto& t : viewers) t.join();
  const long rss_late = server.rss_kib();
  EXPECT_EQ(failures, 0);
  EXPECT_GT(frames, 8 * 20);
  EXPECT_LT(rss_late, rss_early * 1.15 + 4096) << "memory grew from " << rss_early << " KiB";
  EXPECT_EQ(http_get(server.port, "/"), 200);
  RecordProperty("frames", std::to_string(frames.load()));

  // A clean stop on SIGINT
  EXPECT_EQ(server.interrupt(5), 0);
}
