// The upgrade to /v1/stream: Beast answers the handshake, then the socket leaves Asio for a
// WsLoop (ws_loop.cpp), which runs the session on plain non-blocking I/O.
#include <fcntl.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include "server/context.hpp"
#include "server/ws_loop.hpp"

namespace transgesture::server {

namespace {

class Handshake : public std::enable_shared_from_this<Handshake> {
 public:
  Handshake(beast::tcp_stream&& stream, std::shared_ptr<WsConn> conn, std::string early)
      : ws_(std::move(stream)), conn_(std::move(conn)), early_(std::move(early)) {}

  void Start(http::request<http::string_body>&& req) {
    websocket::stream_base::timeout t = websocket::stream_base::timeout::suggested(beast::role_type::server);
    t.handshake_timeout = std::chrono::seconds(10);
    ws_.set_option(t);
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::server, "transgesture");
    }));
    req_ = std::move(req);
    ws_.async_accept(req_, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return;  // conn_ goes without ever being adopted
    beast::error_code e;
    const int fd = beast::get_lowest_layer(ws_).socket().release(e);
    if (e) return;
    const int one = 1, sndbuf = 64 * 1024;  // frames wait in our bounded outbox, not the kernel's
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    conn_->Attach(fd);
    WsLoop& loop = conn_->Loop();
    loop.Adopt(std::move(conn_), std::move(early_));
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::shared_ptr<WsConn> conn_;
  std::string early_;
  http::request<http::string_body> req_;
};

}  // namespace

void start_ws_session(Context& ctx, beast::tcp_stream&& stream, http::request<http::string_body>&& req,
                      std::string early, const StreamOptions& so, int rate, bool f32, std::unique_ptr<VmcSender> vmc) {
  beast::get_lowest_layer(stream).expires_never();
  WsLoop& loop = *ctx.ws_loops[ctx.next_loop++ % ctx.ws_loops.size()];
  auto conn = std::make_shared<WsConn>(ctx, loop, so, rate, f32);
  conn->vmc = std::move(vmc);  // before compute sees the session
  std::make_shared<Handshake>(std::move(stream), std::move(conn), std::move(early))->Start(std::move(req));
}

}  // namespace transgesture::server
