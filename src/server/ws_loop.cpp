#include "server/ws_loop.hpp"

#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/context.hpp"
#include "transgesture/error.hpp"

namespace transgesture::server {

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kInboxSeconds = 2;                    // audio waiting for compute before reads pause
constexpr auto kIdleTimeout = std::chrono::seconds(60);  // nothing received: close 1001
constexpr auto kCloseTimeout = std::chrono::seconds(10);  // a peer that never answers our close
constexpr size_t kReadChunk = 64 * 1024;
constexpr int kReadsPerWake = 4;  // then the other sessions' turn (epoll is level-triggered)
}  // namespace

WsConn::WsConn(Context& ctx, WsLoop& loop, const StreamOptions& so, int rate, bool f32)
    : SessionCore(ctx.gen, so, rate, f32), ctx_(ctx), loop_(loop), parser_(ctx.opt.max_message),
      last_rx_(Clock::now()) {}

WsConn::~WsConn() {
  if (fd_ >= 0) ::close(fd_);
  --ctx_.stats.sessions_active;
}

void WsConn::KickWriter() { loop_.Kick(shared_from_this(), WsLoop::kWrite); }
void WsConn::ResumeRead() { loop_.Kick(shared_from_this(), WsLoop::kRead); }

bool WsConn::on_message(bool text, std::string_view msg) { return text ? on_text(msg) : on_audio(msg); }

bool WsConn::on_text(std::string_view msg) {
  const auto j = nlohmann::json::parse(msg, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return protocol_error(1007, "malformed JSON");
  const auto type = j.find("type");
  if (type == j.end() || !type->is_string() || *type != "end")
    return protocol_error(1008, "unknown message; the only one is {\"type\":\"end\"}");
  {
    std::lock_guard<std::mutex> lock(mu);
    input_end = true;
  }
  ctx_.pool->Wake(this);
  return true;
}

bool WsConn::on_audio(std::string_view msg) {
  if (msg.size() % 2) return protocol_error(1007, "odd byte count: audio is s16le");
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
      if (inbox.size() > size_t(kInboxSeconds * rate)) read_paused = paused_ = true;
    }
  }
  if (after_end) return protocol_error(1008, "audio after {\"type\":\"end\"}");
  ctx_.pool->Wake(this);
  return true;
}

bool WsConn::protocol_error(uint16_t code, const std::string& reason) {
  ++ctx_.stats.protocol_errors_total;
  Fail(code, reason);
  return false;
}

WsLoop::WsLoop(Context& ctx) : ctx_(ctx), rbuf_(kReadChunk) {
  ep_ = epoll_create1(EPOLL_CLOEXEC);
  efd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (ep_ < 0 || efd_ < 0) fail("serve", std::string("cannot create the WebSocket loop's epoll: ") + std::strerror(errno));
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.ptr = nullptr;  // the eventfd
  epoll_ctl(ep_, EPOLL_CTL_ADD, efd_, &ev);
  now_ = last_sweep_ = Clock::now();
  thread_ = std::thread([this] { run(); });
}

WsLoop::~WsLoop() {
  stop_ = true;
  const uint64_t one = 1;
  [[maybe_unused]] auto r = ::write(efd_, &one, sizeof one);
  thread_.join();
  std::vector<WsConn*> open;
  for (auto& [p, c] : conns_) open.push_back(p);
  for (WsConn* c : open) finish(*c);
  finished_.clear();
  pending_.clear();
  ::close(efd_);
  ::close(ep_);
}

void WsLoop::Adopt(std::shared_ptr<WsConn> c, std::string early) {
  bool wake;
  {
    std::lock_guard<std::mutex> lock(mu_);
    wake = pending_.empty();
    pending_.push_back({std::move(c), kAdopt, std::move(early)});
  }
  if (wake) {
    const uint64_t one = 1;
    [[maybe_unused]] auto r = ::write(efd_, &one, sizeof one);
  }
}

void WsLoop::Kick(std::shared_ptr<WsConn> c, uint8_t what) {
  bool wake;
  {
    std::lock_guard<std::mutex> lock(mu_);
    wake = pending_.empty();
    pending_.push_back({std::move(c), what, {}});
  }
  if (wake) {
    const uint64_t one = 1;
    [[maybe_unused]] auto r = ::write(efd_, &one, sizeof one);
  }
}

void WsLoop::run() {
  std::vector<epoll_event> evs(256);
  std::vector<Pending> todo;
  while (!stop_) {
    const int n = epoll_wait(ep_, evs.data(), int(evs.size()), 200);
    now_ = Clock::now();
    for (int i = 0; i < n; ++i) {
      auto* c = static_cast<WsConn*>(evs[size_t(i)].data.ptr);
      if (!c) {
        uint64_t v;
        [[maybe_unused]] auto r = ::read(efd_, &v, sizeof v);
        continue;
      }
      if (c->state_ == WsConn::State::kClosed) continue;
      if (evs[size_t(i)].events & EPOLLOUT) flush(*c);
      if (c->state_ != WsConn::State::kClosed && (evs[size_t(i)].events & (EPOLLIN | EPOLLHUP | EPOLLERR)))
        on_readable(*c);
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      todo.swap(pending_);
    }
    for (Pending& p : todo) {
      WsConn& c = *p.c;
      if (p.what & kAdopt) {
        conns_.emplace(&c, p.c);
        epoll_event ev{};
        ev.events = EPOLLIN;
        ev.data.ptr = &c;
        if (epoll_ctl(ep_, EPOLL_CTL_ADD, c.fd_, &ev) != 0) {
          finish(c);
          continue;
        }
        if (ctx_.draining) {
          start_close(c, 1001, "server shutting down");
          continue;
        }
        ctx_.pool->Add(p.c);
        if (!p.early.empty()) c.parser_.Feed(p.early.data(), p.early.size()), process(c);
        continue;
      }
      if (c.state_ == WsConn::State::kClosed) continue;
      if ((p.what & kRead) && c.paused_) {
        c.paused_ = false;
        c.last_rx_ = now_;  // the time it waited for us is not the client's idleness
        process(c);  // what was already received first
        if (!c.paused_ && c.state_ != WsConn::State::kClosed) c.reading_ = true, update_events(c);
      }
      if ((p.what & kWrite) && c.state_ != WsConn::State::kClosed) {
        flush(c);
        // A close from compute may find frames read before a pause: the peer's close among them.
        if (c.state_ == WsConn::State::kClosing && c.parser_.Buffered()) process(c);
      }
    }
    todo.clear();
    if (now_ - last_sweep_ > std::chrono::milliseconds(500)) sweep();
    finished_.clear();
  }
}

void WsLoop::on_readable(WsConn& c) {
  for (int i = 0; i < kReadsPerWake; ++i) {
    const ssize_t n = ::recv(c.fd_, rbuf_.data(), rbuf_.size(), 0);
    if (n > 0) {
      c.parser_.Feed(rbuf_.data(), size_t(n));
      c.last_rx_ = now_;
      if (size_t(n) < rbuf_.size()) break;
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    if (n < 0 && errno == EINTR) continue;
    process(c);  // what came before the end still counts (e.g. a close frame)
    if (c.state_ != WsConn::State::kClosed) gone(c), finish(c);
    return;
  }
  process(c);
}

// Handles the complete frames received, until the session pauses or closes (a pause holds
// only while open: once closing, the frames read are for the close handshake).
void WsLoop::process(WsConn& c) {
  while ((!c.paused_ || c.state_ == WsConn::State::kClosing) && c.state_ != WsConn::State::kClosed) {
    const WsEvent e = c.parser_.Next();
    switch (e.kind) {
      case WsEvent::kNone:
        return;
      case WsEvent::kMessage:
        if (c.state_ == WsConn::State::kOpen && !c.on_message(e.text, e.payload)) flush(c);
        break;
      case WsEvent::kPing:
        if (c.state_ == WsConn::State::kOpen) pong(c, e.payload);
        break;
      case WsEvent::kPong:
        break;
      case WsEvent::kClose:
        c.peer_closed_ = true;
        gone(c);
        if (c.state_ == WsConn::State::kOpen) start_close(c, e.code, {});  // echo, then end
        else if (c.wpos_ == c.wbuf_.size()) finish(c);
        return;
      case WsEvent::kError:
        ++ctx_.stats.protocol_errors_total;
        c.peer_closed_ = true;  // the parser reads no more, the peer's close neither: end once ours went
        gone(c);
        if (c.state_ == WsConn::State::kOpen) start_close(c, e.code, e.reason);
        else finish(c);
        return;
    }
  }
  if (c.paused_ && c.reading_ && c.state_ == WsConn::State::kOpen) c.reading_ = false, update_events(c);
}

// Answers a ping. While earlier bytes wait for the socket, only the latest ping gets its pong
// (RFC 6455 5.5.3): a client that pings but never reads cannot grow wbuf_ without bound.
void WsLoop::pong(WsConn& c, std::string_view payload) {
  if (c.wpos_ < c.wbuf_.size()) {
    c.pong_.assign(payload);
    c.pong_due_ = true;
    return;
  }
  ws_append_frame(c.wbuf_, WsOp::kPong, payload);
  flush(c);
}

// Sends what waits; when all of it went, takes every queued message of the session at once.
void WsLoop::flush(WsConn& c) {
  for (;;) {
    while (c.wpos_ < c.wbuf_.size()) {
      const ssize_t n = ::send(c.fd_, c.wbuf_.data() + c.wpos_, c.wbuf_.size() - c.wpos_, MSG_NOSIGNAL);
      if (n > 0) {
        c.wpos_ += size_t(n);
        c.last_rx_ = now_;  // a client reading its frames is not idle either
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (!c.want_out_) c.want_out_ = true, update_events(c);
        return;
      }
      gone(c);
      return finish(c);
    }
    if (!c.wbuf_.empty()) {
      ctx_.stats.bytes_sent_total += int64_t(c.wbuf_.size());
      ctx_.stats.frames_sent_total += c.wframes_;
      c.wbuf_.clear();
      c.wpos_ = 0;
      c.wframes_ = 0;
    }
    if (c.pong_due_ && c.state_ == WsConn::State::kOpen) {
      c.pong_due_ = false;
      ws_append_frame(c.wbuf_, WsOp::kPong, c.pong_);
      continue;
    }
    if (c.want_out_) c.want_out_ = false, update_events(c);
    if (c.state_ == WsConn::State::kClosing) {
      if (c.peer_closed_) finish(c);  // both close frames went: the server ends the TCP connection
      return;
    }
    std::deque<OutMsg> batch;
    {
      std::lock_guard<std::mutex> lock(c.mu);
      if (c.outbox.empty()) {
        c.writer_active = false;
        return;
      }
      batch.swap(c.outbox);
    }
    for (OutMsg& m : batch) {
      if (!m.data.empty() || m.frame) ws_append_frame(c.wbuf_, m.binary ? WsOp::kBinary : WsOp::kText, m.data);
      if (m.frame) ++c.wframes_;
      if (m.close_code) {
        start_close(c, m.close_code, m.close_reason);
        return;
      }
    }
  }
}

// Queues our close frame; the connection ends when the peer answers (or the deadline).
void WsLoop::start_close(WsConn& c, uint16_t code, std::string_view reason) {
  if (c.state_ != WsConn::State::kOpen) return;
  c.state_ = WsConn::State::kClosing;
  c.deadline_ = now_ + kCloseTimeout;
  gone(c);
  if (!c.reading_) c.reading_ = true, update_events(c);  // paused or not, the peer's close must be read
  ws_append_close(c.wbuf_, code, reason.substr(0, 120));
  flush(c);
}

void WsLoop::finish(WsConn& c) {
  if (c.state_ == WsConn::State::kClosed) return;
  c.state_ = WsConn::State::kClosed;
  gone(c);
  if (c.fd_ >= 0) {
    epoll_ctl(ep_, EPOLL_CTL_DEL, c.fd_, nullptr);
    ::close(c.fd_);
    c.fd_ = -1;
  }
  if (auto it = conns_.find(&c); it != conns_.end()) {
    finished_.push_back(std::move(it->second));
    conns_.erase(it);
  }
}

// The session is over for compute: it lets go of it now, not at its next round.
void WsLoop::gone(WsConn& c) {
  {
    std::lock_guard<std::mutex> lock(c.mu);
    if (c.dead && c.outbox.empty()) return;
    c.dead = true;
    c.outbox.clear();
  }
  ctx_.pool->Wake(&c);
}

void WsLoop::update_events(WsConn& c) {
  epoll_event ev{};
  ev.events = (c.reading_ ? EPOLLIN : 0u) | (c.want_out_ ? EPOLLOUT : 0u);
  ev.data.ptr = &c;
  epoll_ctl(ep_, EPOLL_CTL_MOD, c.fd_, &ev);
}

// Idle sessions, peers that never answer our close, and writes stuck after compute gave up.
void WsLoop::sweep() {
  last_sweep_ = now_;
  std::vector<WsConn*> late;
  for (auto& [p, c] : conns_) {
    if (c->deadline_ != Clock::time_point{} && now_ > c->deadline_) late.push_back(p);
    else if (c->state_ == WsConn::State::kOpen && !c->paused_ && now_ - c->last_rx_ > kIdleTimeout) late.push_back(p);
    else if (c->state_ == WsConn::State::kOpen && c->wpos_ < c->wbuf_.size() && c->deadline_ == Clock::time_point{}) {
      std::lock_guard<std::mutex> lock(c->mu);
      if (c->dead) c->deadline_ = now_ + kCloseTimeout;  // compute closed it (too slow) but it reads nothing
    }
  }
  for (WsConn* c : late) {
    if (c->state_ == WsConn::State::kOpen && c->deadline_ == Clock::time_point{}) start_close(*c, 1001, "idle timeout");
    else finish(*c);
  }
}

}  // namespace transgesture::server
