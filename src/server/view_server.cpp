// The viewer's server, on one I/O thread (Boost.Asio, asynchronous): HTTP requests get the
// embedded page, a WebSocket upgrade gets a viewer session that renders the newest request it
// has (latest wins). Renders run on the renderer's own thread, one at a time in arrival order
// across viewers. Every connection has a deadline; the number of connections is capped.
#include "view_server.h"

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <deque>
#include <list>
#include <memory>
#include <optional>
#include <stop_token>

#include "access.h"
#include "frame_renderer.h"
#include "fvr/error.h"

namespace fvr::server {

extern const std::string_view web_index_html, web_app_js, web_style_css;

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace ip = boost::asio::ip;
using tcp = ip::tcp;

class HttpSession;
class ViewerSession;

// What the sessions share, on the I/O thread; the worker's jobs use only `renderer` and `io`.
struct Server {
  Server(boost::asio::io_context& io, tcp::acceptor& acceptor, FrameRenderer& renderer,
         const ViewServerOptions& options, const ip::address& address, int port)
      : io(io),
        acceptor(acceptor),
        renderer(renderer),
        options(options),
        policy(address, port),
        token(make_token()),
        timeout(static_cast<long>(options.idle_timeout * 1000)) {}

  void accept();
  void on_accept(beast::error_code ec, tcp::socket socket);
  bool close_oldest_request();  // false when there is none
  void stop();
  template <typename T>
  static std::size_t live(std::list<std::weak_ptr<T>>& list) {
    list.remove_if([](const std::weak_ptr<T>& w) { return w.expired(); });
    return list.size();
  }

  boost::asio::io_context& io;
  tcp::acceptor& acceptor;
  FrameRenderer& renderer;
  const ViewServerOptions& options;
  const HostPolicy policy;
  const std::string token;
  const std::chrono::milliseconds timeout;
  boost::asio::steady_timer retry{io};
  bool stopping = false;
  std::chrono::steady_clock::time_point last_accept_warning{};
  std::list<std::weak_ptr<HttpSession>> requests;  // oldest first
  std::list<std::weak_ptr<ViewerSession>> viewers;
  // Last, so that it ends first: the render it may be running finishes while all the above
  // still exist, and the sessions its queued jobs hold end with it
  Worker worker;
};

std::string_view view(beast::string_view s) {
  return {s.data(), s.size()};
}

// --- HTTP -------------------------------------------------------------------------------

using Response = http::response<http::string_body>;

constexpr const char* kPlainPolicy =
    "default-src 'none'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'";

Response response(unsigned version, http::status status, const std::string& type,
                  std::string body) {
  Response res(status, version);
  res.set(http::field::server, "fvr");
  res.set(http::field::cache_control, "no-store");
  res.set(http::field::content_type, type);
  res.set("X-Content-Type-Options", "nosniff");
  res.set("X-Frame-Options", "DENY");
  res.set("Referrer-Policy", "no-referrer");
  res.set("Cross-Origin-Resource-Policy", "same-origin");
  res.set("Content-Security-Policy", kPlainPolicy);
  res.keep_alive(false);
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

Response plain(unsigned version, http::status status, std::string body) {
  return response(version, status, "text/plain; charset=utf-8", std::move(body));
}

// A connection before (or instead of) a WebSocket: reads one request within the deadline,
// answers it and closes, or hands the connection to a viewer session.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Server& s, tcp::socket socket) : s_(s), stream_(std::move(socket)) {}

  void start() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(16 * 1024);
    stream_.expires_after(s_.timeout);  // the whole request, however slowly it trickles in
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    stream_.close();
  }

 private:
  void on_read(beast::error_code ec, std::size_t) {
    if (ec) return close();  // malformed, too large, too slow or abandoned
    http::request<http::string_body> req = parser_->release();
    std::optional<Response> res = answer(req);
    if (!res) return;  // now a viewer session
    res_ = std::move(*res);
    stream_.expires_after(s_.timeout);
    http::async_write(stream_, res_,
                      beast::bind_front_handler(&HttpSession::on_write, shared_from_this()));
  }

  void on_write(beast::error_code, std::size_t) {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.close();
  }

  // The response, or nothing when the connection became a viewer session.
  std::optional<Response> answer(http::request<http::string_body>& req);

  Server& s_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Response res_;
};

// --- WebSocket session ------------------------------------------------------------------

class ViewerSession : public std::enable_shared_from_this<ViewerSession> {
 public:
  ViewerSession(Server& s, beast::tcp_stream stream) : s_(s), ws_(std::move(stream)) {}

  void start(http::request<http::string_body> req) {
    req_ = std::move(req);
    beast::get_lowest_layer(ws_).expires_never();  // the WebSocket keeps its own time
    websocket::stream_base::timeout t;
    t.handshake_timeout = s_.timeout;
    t.idle_timeout = s_.timeout;  // a ping at half of it; closed if the peer stays silent
    t.keep_alive_pings = true;
    ws_.set_option(t);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "fvr"); }));
    ws_.read_message_max(64 * 1024);
    ws_.async_accept(req_,
                     beast::bind_front_handler(&ViewerSession::on_accept, shared_from_this()));
  }

  void close() {
    closed_ = true;
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).close();
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return close();
    send({{false, s_.renderer.info()}});
    read();
  }

  void read() {
    ws_.async_read(buffer_, beast::bind_front_handler(&ViewerSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) return close();  // closed, too large a message, or the peer went silent
    if (!ws_.got_text()) {
      send({error_message(0, "binary messages are not accepted")});
    } else {
      const std::string text = beast::buffers_to_string(buffer_.data());
      try {
        Request r = s_.renderer.parse(text);
        (r.type == "save" ? pending_save_ : pending_render_) = std::move(r);
      } catch (const Error& e) {
        send({error_message(request_id(text), e.what())});
      }
    }
    buffer_.consume(buffer_.size());
    if (closed_) return;
    render_next();
    read();
  }

  // A save first (it asked for an exact file), then the newest view: one at a time, the next
  // once the reply to the last is written
  void render_next() {
    if (busy_ || closed_ || s_.stopping) return;
    std::optional<Request>& next = pending_save_ ? pending_save_ : pending_render_;
    if (!next) return;
    busy_ = true;
    s_.worker.post([self = shared_from_this(), r = std::move(*next)]() mutable {
      std::vector<Message> reply;
      try {
        if (!self->closed_) reply = self->s_.renderer.render(r);
      } catch (const std::exception& e) {
        reply = {error_message(r.id, std::string("the render failed: ") + e.what())};
      }
      boost::asio::io_context& io = self->s_.io;
      // The session ends on the I/O thread, never here
      boost::asio::post(io, [self = std::move(self), reply = std::move(reply)]() mutable {
        self->on_rendered(std::move(reply));
      });
    });
    next.reset();
  }

  void on_rendered(std::vector<Message> reply) {
    if (closed_) return;
    if (reply.empty()) {
      busy_ = false;
      return render_next();
    }
    send(std::move(reply), true);
  }

  // Queues whole messages (a header is never parted from its pixels); a peer that lets many
  // pile up unread is dropped. `reply`: they answer the render that keeps this session busy.
  void send(std::vector<Message> messages, bool reply = false) {
    for (auto& m : messages) out_.push_back({std::move(m), false});
    out_.back().ends_reply = reply;
    if (out_.size() > 64) return close();
    if (!writing_) write();
  }

  void write() {
    writing_ = true;
    ws_.text(!out_.front().message.binary);
    ws_.async_write(boost::asio::buffer(out_.front().message.data),
                    beast::bind_front_handler(&ViewerSession::on_write, shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    writing_ = false;
    if (ec) return close();
    const bool ended_reply = out_.front().ends_reply;
    out_.pop_front();
    if (!out_.empty()) write();
    if (ended_reply) {
      busy_ = false;
      render_next();
    }
  }

  struct Outgoing {
    Message message;
    bool ends_reply;
  };

  Server& s_;
  websocket::stream<beast::tcp_stream> ws_;
  http::request<http::string_body> req_;
  beast::flat_buffer buffer_;
  std::optional<Request> pending_save_, pending_render_;
  std::atomic<bool> closed_{false};  // read by the worker, to skip a render nobody awaits
  bool busy_ = false;                // a render queued or running, or its reply being written
  bool writing_ = false;
  std::deque<Outgoing> out_;
};

std::optional<Response> HttpSession::answer(http::request<http::string_body>& req) {
  const unsigned version = req.version();
  beast::error_code ec;
  const ip::address local = stream_.socket().local_endpoint(ec).address();
  const std::string_view host = view(req[http::field::host]);
  if (!s_.policy.host_allowed(host, local))
    return plain(version, http::status::forbidden,
                 "forbidden: the Host is not this server's address and port\n");
  if (req.method() != http::verb::get) {
    Response res = plain(version, http::status::method_not_allowed, "only GET\n");
    res.set(http::field::allow, "GET");
    return res;
  }
  const std::string_view target = view(req.target());
  const std::string_view path = target_path(target);
  const auto token = query_value(target, "token");
  const bool authorised = token && same_secret(*token, s_.token);
  if (path == "/ws") {
    if (!websocket::is_upgrade(req))
      return plain(version, http::status::bad_request, "a WebSocket only\n");
    // A page of another site may open a WebSocket here: only this server's page may
    if (!authorised || !s_.policy.origin_allowed(view(req[http::field::origin]), local))
      return plain(version, http::status::forbidden, "forbidden\n");
    if (Server::live(s_.viewers) >= static_cast<std::size_t>(s_.options.max_viewers))
      return plain(version, http::status::service_unavailable, "too many viewers\n");
    auto viewer = std::make_shared<ViewerSession>(s_, std::move(stream_));
    s_.viewers.push_back(viewer);
    viewer->start(std::move(req));
    return std::nullopt;
  }
  if (path == "/" || path == "/index.html") {
    if (!authorised)
      return plain(version, http::status::forbidden,
                   "forbidden: open the URL fvr view printed, with its token\n");
    Response res = response(version, http::status::ok, "text/html; charset=utf-8",
                            std::string(web_index_html));
    // Scripts and styles from this server only; the WebSocket to it; no framing
    res.set("Content-Security-Policy",
            "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
            "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'");
    return res;
  }
  if (path == "/app.js")
    return response(version, http::status::ok, "text/javascript; charset=utf-8",
                    std::string(web_app_js));
  if (path == "/style.css")
    return response(version, http::status::ok, "text/css; charset=utf-8",
                    std::string(web_style_css));
  return plain(version, http::status::not_found, "not found\n");
}

// --- Accepting --------------------------------------------------------------------------

void Server::accept() {
  acceptor.async_accept(
      [this](beast::error_code ec, tcp::socket socket) { on_accept(ec, std::move(socket)); });
}

void Server::on_accept(beast::error_code ec, tcp::socket socket) {
  if (stopping) return;
  if (ec) {
    // Out of descriptors or memory: free the oldest waiting connection and try again, or wait
    // a little when there is none; never spin on the error
    const int e = ec.value();
    const bool resources = ec.category() == boost::system::system_category() &&
                           (e == EMFILE || e == ENFILE || e == ENOBUFS || e == ENOMEM);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_accept_warning > std::chrono::minutes(1)) {
      last_accept_warning = now;
      std::fprintf(stderr, "fvr view: cannot accept a connection (%s); retrying\n",
                   ec.message().c_str());
    }
    if (resources && close_oldest_request()) return accept();
    retry.expires_after(std::chrono::milliseconds(100));
    retry.async_wait([this](beast::error_code e) {
      if (!e && !stopping) accept();
    });
    return;
  }
  try {
    beast::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);  // frames are two messages: no Nagle delay
    if (live(requests) >= static_cast<std::size_t>(options.max_requests)) close_oldest_request();
    auto session = std::make_shared<HttpSession>(*this, std::move(socket));
    requests.push_back(session);
    session->start();
  } catch (const std::exception&) {
    // Refused: the socket closes with it
  }
  accept();
}

bool Server::close_oldest_request() {
  if (live(requests) == 0) return false;
  if (auto oldest = requests.front().lock()) oldest->close();
  requests.pop_front();
  return true;
}

void Server::stop() {
  stopping = true;
  beast::error_code ec;
  acceptor.close(ec);
  retry.cancel();
  for (auto& w : requests)
    if (auto p = w.lock()) p->close();
  for (auto& w : viewers)
    if (auto p = w.lock()) p->close();
}

}  // namespace

int run_view_server(const Volume& volume, const ViewServerOptions& options, std::stop_token stop) {
  const ip::address address = parse_listen_address(options.host);
  if (!(options.idle_timeout > 0)) throw UsageError("the idle timeout must be positive");
  const std::string exposed = exposure(address);
  if (!exposed.empty())
    std::fprintf(stderr,
                 "fvr: warning: listening on %s: anyone who can reach it and learns the URL can "
                 "view the volume (an SSH tunnel to 127.0.0.1 is safer: see docs/viewer.md)\n",
                 exposed.c_str());
  boost::asio::io_context io(1);
  tcp::acceptor acceptor(io);
  try {
    const tcp::endpoint endpoint(address, static_cast<unsigned short>(options.port));
    acceptor.open(endpoint.protocol());
    acceptor.set_option(boost::asio::socket_base::reuse_address(true));
    acceptor.bind(endpoint);
    acceptor.listen();
  } catch (const std::exception& e) {
    throw Error("cannot listen on " + url_host(address) + ":" + std::to_string(options.port) +
                ": " + e.what());
  }
  const int port = acceptor.local_endpoint().port();

  FrameRenderer renderer(volume, options);  // connections wait in the backlog meanwhile
  Server s(io, acceptor, renderer, options, address, port);
  std::printf("fvr view: http://%s:%d/?token=%s\n", url_host(reachable_address(address)).c_str(),
              port, s.token.c_str());
  std::fflush(stdout);

  // A stop request, from whichever thread, is carried out on the I/O thread
  const std::stop_callback on_stop(stop, [&] { boost::asio::post(io, [&] { s.stop(); }); });
  s.accept();
  // A handler that throws (out of memory, say) loses its connection, not the server
  for (;;) {
    try {
      io.run();
      break;
    } catch (const std::exception& e) {
      if (!options.quiet) std::fprintf(stderr, "fvr view: %s\n", e.what());
    }
  }
  if (!options.quiet) std::fprintf(stderr, "fvr view: stopped\n");
  return 0;
}

}  // namespace fvr::server
