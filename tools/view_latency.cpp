// Input-to-frame latency of fvr view: connects to a running server as a viewer would, sends
// view requests as a drag does (coarse, level 2) and as a release does (full), and prints the
// time from sending a request to having its frame's pixels, median and p90.
//   view_latency URL [REQUESTS] [SIZE]      (URL: as fvr view printed it, with its token)
#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace beast = boost::beast;
using tcp = boost::asio::ip::tcp;
using json = nlohmann::json;

int main(int argc, char** argv) {
  // http://HOST:PORT/?token=T, HOST an IPv4 address or a bracketed IPv6 one
  const std::string url = argc > 1 ? argv[1] : "";
  const auto slash = url.find('/', 7), colon = url.rfind(':', slash), query = url.find("?token=");
  if (url.rfind("http://", 0) != 0 || slash == std::string::npos || colon < 7 ||
      query == std::string::npos) {
    std::fprintf(stderr, "usage: view_latency URL [REQUESTS] [SIZE]   (the URL fvr view prints)\n");
    return 2;
  }
  const std::string host_port = url.substr(7, slash - 7), host = url.substr(7, colon - 7);
  const std::string address = host[0] == '[' ? host.substr(1, host.size() - 2) : host;
  const int port = std::atoi(url.c_str() + colon + 1), count = argc > 2 ? std::atoi(argv[2]) : 100,
            size = argc > 3 ? std::atoi(argv[3]) : 512;
  boost::asio::io_context io;
  beast::websocket::stream<tcp::socket> ws(io);
  ws.next_layer().connect(tcp::endpoint(boost::asio::ip::make_address(address), port));
  ws.next_layer().set_option(tcp::no_delay(true));
  ws.set_option(beast::websocket::stream_base::decorator([&](beast::websocket::request_type& r) {
    r.set(beast::http::field::origin, "http://" + host_port);  // as the viewer's page does
  }));
  ws.handshake(host_port, "/ws" + url.substr(query));
  beast::flat_buffer b;
  ws.read(b);
  const json info = json::parse(beast::buffers_to_string(b.data()));
  for (int level : {2, 0}) {
    std::vector<double> ms, render_ms;
    for (int i = 0; i < count; ++i) {
      const double a = 3.7 * i * M_PI / 180;
      const json req = {{"type", "render"},
                        {"id", i + 1},
                        {"direction", {std::sin(a), std::cos(a), 0.3}},
                        {"up", {0, 0, 1}},
                        {"center", info["center"]},
                        {"width", size},
                        {"height", size},
                        {"pixel_spacing", info["pixel_spacing"]},
                        {"level", level},
                        {"window", "auto"}};
      const auto t0 = std::chrono::steady_clock::now();
      ws.text(true);
      ws.write(boost::asio::buffer(req.dump()));
      beast::flat_buffer h, p;
      ws.read(h);
      const json head = json::parse(beast::buffers_to_string(h.data()));
      if (head["type"] != "frame") {
        std::fprintf(stderr, "error: %s\n", head.dump().c_str());
        return 1;
      }
      ws.read(p);
      ms.push_back(1e3 *
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      render_ms.push_back(head["ms"].get<double>());
    }
    std::sort(ms.begin(), ms.end());
    std::sort(render_ms.begin(), render_ms.end());
    std::printf(
        "level %d, %dx%d: input-to-frame median %.2f ms, p90 %.2f ms (render %.2f ms), %d frames\n",
        level, size, size, ms[ms.size() / 2], ms[ms.size() * 9 / 10],
        render_ms[render_ms.size() / 2], count);
  }
  return 0;
}
