// One WebSocket session (/v1/stream): reads audio and {"type":"end"}, writes the frames
// compute queued, one message at a time, on its strand. Protocol errors close it with a
// code (docs/protocol.md); the other sessions are not affected.
#include <cstring>
#include <nlohmann/json.hpp>

#include "server/context.hpp"

namespace transgesture::server {

namespace {

constexpr double kInboxSeconds = 2;  // audio waiting for compute before reads pause

class WsSession : public SessionCore, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(Context& ctx, beast::tcp_stream&& stream, const StreamOptions& so, int rate, bool f32)
      : SessionCore(ctx.gen, so, rate, f32), ctx_(ctx), ws_(std::move(stream)), close_timer_(ws_.get_executor()) {}
  ~WsSession() override { --ctx_.stats.sessions_active; }

  void Start(http::request<http::string_body>&& req) {
    websocket::stream_base::timeout t = websocket::stream_base::timeout::suggested(beast::role_type::server);
    t.handshake_timeout = std::chrono::seconds(10);
    t.idle_timeout = std::chrono::seconds(60);
    ws_.set_option(t);
    ws_.read_message_max(ctx_.opt.max_message);
    ws_.auto_fragment(false);
    // Frames wait in our bounded outbox, not in a large kernel buffer.
    beast::get_lowest_layer(ws_).socket().set_option(asio::socket_base::send_buffer_size(64 * 1024));
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::server, "transgesture");
    }));
    req_ = std::move(req);
    ws_.async_accept(req_, beast::bind_front_handler(&WsSession::on_accept, shared_from_this()));
  }

  void KickWriter() override {
    asio::post(ws_.get_executor(), beast::bind_front_handler(&WsSession::do_write, shared_from_this()));
  }
  void ResumeRead() override {
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      bool dead_now;
      {
        std::lock_guard<std::mutex> lock(self->mu);
        dead_now = self->dead;
      }
      if (!self->reading_ && !self->closing_ && !dead_now) self->do_read();
    });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return gone();
    if (ctx_.draining) return close_now(websocket::close_code::going_away, "server shutting down");
    ctx_.pool->Add(shared_from_this());
    do_read();
  }

  void do_read() {
    reading_ = true;
    ws_.async_read(buf_, beast::bind_front_handler(&WsSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, size_t) {
    reading_ = false;
    if (ec) {
      if (ec == websocket::error::message_too_big) ++ctx_.stats.protocol_errors_total;  // Beast sent 1009
      return gone();
    }
    const bool text = ws_.got_text();
    const std::string_view msg(static_cast<const char*>(buf_.data().data()), buf_.size());
    const bool ok = text ? on_text(msg) : on_audio(msg);
    buf_.consume(buf_.size());
    if (!ok) return;
    bool paused;
    {
      std::lock_guard<std::mutex> lock(mu);
      paused = read_paused;
    }
    if (!paused) do_read();
  }

  bool on_text(std::string_view msg) {
    const auto j = nlohmann::json::parse(msg, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return protocol_error(websocket::close_code::bad_payload, "malformed JSON");
    const auto type = j.find("type");
    if (type == j.end() || !type->is_string() || *type != "end")
      return protocol_error(websocket::close_code::policy_error, "unknown message; the only one is {\"type\":\"end\"}");
    {
      std::lock_guard<std::mutex> lock(mu);
      input_end = true;
    }
    ctx_.pool->Wake(this);
    return true;
  }

  bool on_audio(std::string_view msg) {
    if (msg.size() % 2) return protocol_error(websocket::close_code::bad_payload, "odd byte count: audio is s16le");
    bool after_end = false;
    {
      std::lock_guard<std::mutex> lock(mu);
      if (input_end) {
        if (ctx_.draining) return true;  // audio after the drain point is dropped
        after_end = true;
      } else {
        const size_t n = msg.size() / 2, old = inbox.size();
        inbox.resize(old + n);
        for (size_t i = 0; i < n; ++i) {
          int16_t v;
          std::memcpy(&v, msg.data() + 2 * i, 2);
          inbox[old + i] = float(v) / 32768.f;
        }
        if (inbox.size() > size_t(kInboxSeconds * rate)) read_paused = true;
      }
    }
    if (after_end) return protocol_error(websocket::close_code::policy_error, "audio after {\"type\":\"end\"}");
    ctx_.pool->Wake(this);
    return true;
  }

  bool protocol_error(websocket::close_code code, const std::string& reason) {
    ++ctx_.stats.protocol_errors_total;
    Fail(uint16_t(code), reason);
    return false;
  }

  void do_write() {
    if (writing_ || closing_) return;
    OutMsg m;
    {
      std::lock_guard<std::mutex> lock(mu);
      if (outbox.empty()) {
        writer_active = false;
        return;
      }
      m = std::move(outbox.front());
      outbox.pop_front();
    }
    current_ = std::move(m);
    if (current_.data.empty() && !current_.frame) return close_now(current_.close_code, current_.close_reason);
    writing_ = true;
    ws_.binary(current_.binary);
    ws_.async_write(asio::buffer(current_.data), beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
  }

  void on_write(beast::error_code ec, size_t n) {
    writing_ = false;
    if (ec) return gone();
    ctx_.stats.bytes_sent_total += int64_t(n);
    if (current_.frame) ++ctx_.stats.frames_sent_total;
    if (current_.close_code) return close_now(current_.close_code, current_.close_reason);
    do_write();
  }

  // Sends the close frame; a peer that never answers is cut off by the close timer.
  void close_now(uint16_t code, const std::string& reason) {
    if (closing_) return;
    closing_ = true;
    {
      std::lock_guard<std::mutex> lock(mu);
      dead = true;
      outbox.clear();
    }
    ctx_.pool->Wake(this);  // compute lets go of it now, not at its next round
    close_timer_.expires_after(std::chrono::seconds(10));
    close_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (!ec) beast::get_lowest_layer(self->ws_).socket().close(ec);
    });
    const std::string why = reason.substr(0, 120);
    websocket::close_reason r(static_cast<websocket::close_code>(code), beast::string_view(why.data(), why.size()));
    ws_.async_close(r, [self = shared_from_this()](beast::error_code) { self->close_timer_.cancel(); });
  }

  void gone() {
    {
      std::lock_guard<std::mutex> lock(mu);
      dead = true;
      outbox.clear();
    }
    ctx_.pool->Wake(this);
  }

  Context& ctx_;
  websocket::stream<beast::tcp_stream> ws_;
  asio::steady_timer close_timer_;
  beast::flat_buffer buf_;
  http::request<http::string_body> req_;
  OutMsg current_;
  bool reading_ = false, writing_ = false, closing_ = false;
};

}  // namespace

void start_ws_session(Context& ctx, beast::tcp_stream&& stream, http::request<http::string_body>&& req,
                      const StreamOptions& so, int rate, bool f32, std::unique_ptr<VmcSender> vmc) {
  beast::get_lowest_layer(stream).expires_never();
  auto s = std::make_shared<WsSession>(ctx, std::move(stream), so, rate, f32);
  s->vmc = std::move(vmc);  // before compute sees the session
  s->Start(std::move(req));
}

}  // namespace transgesture::server
