#include "load_client.hpp"

#include <algorithm>
#include <arpa/inet.h>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <numeric>
#include <stdexcept>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

namespace serve_bench {

constexpr auto kTick = std::chrono::milliseconds(1);  // the pacing loop's period

Messages::Messages(const Config& c, const std::vector<int16_t>& pcm)
    : per(size_t(16 * c.chunk_ms)), total(size_t(c.seconds * 16000)), chunks((total + per - 1) / per) {
  if (total == 0) throw std::runtime_error("--seconds is under one sample");
  period = std::min(chunks - 1, pcm.size() / std::gcd(pcm.size(), per));
  std::vector<int16_t> s;
  auto frame = [&](size_t j, std::string& out) {
    s.resize(std::min(per, total - j * per));
    for (size_t i = 0; i < s.size(); ++i) s[i] = pcm[(j * per + i) % pcm.size()];  // s16le on a little-endian host
    ws::append_frame(out, ws::kBinary, s.data(), s.size() * 2);
  };
  full.resize(period);
  for (size_t j = 0; j < period; ++j) frame(j, full[j]);
  frame(chunks - 1, last);
  ws::append_frame(last, ws::kText, R"({"type":"end"})", 14);
}

void Client::Run() {
  sockaddr_storage addr{};
  socklen_t len = sizeof(sockaddr_in);
  auto* v4 = reinterpret_cast<sockaddr_in*>(&addr);
  auto* v6 = reinterpret_cast<sockaddr_in6*>(&addr);
  if (inet_pton(AF_INET, c_.host.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(uint16_t(c_.port));
  } else if (inet_pton(AF_INET6, c_.host.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(uint16_t(c_.port));
    len = sizeof(sockaddr_in6);
  } else {
    throw std::runtime_error("--host must be an IP address: " + c_.host);
  }
  ep_ = epoll_create1(EPOLL_CLOEXEC);
  for (int i = 0; i < c_.sessions; ++i) {
    ss_[size_t(i)].offset = c_.ramp * i / c_.sessions + 0.5;
    connect_one(i, addr, len);
  }
  std::vector<epoll_event> evs(512);
  auto wake = Clock::now();
  while (open_ > 0) {
    // One pass a tick, sleeping rather than waiting in epoll, so that each pass finds many
    // sockets' bytes (10 % less CPU than waking per event); an arrival is seen up to ~1 ms late.
    wake = std::max(wake + kTick, Clock::now());
    std::this_thread::sleep_until(wake);
    int n = 0;
    do {
      n = epoll_wait(ep_, evs.data(), int(evs.size()), 0);
      const auto now = Clock::now();
      for (int e = 0; e < n; ++e) {
        Session& s = ss_[evs[size_t(e)].data.u32];
        const int i = int(evs[size_t(e)].data.u32);
        const uint32_t ev = evs[size_t(e)].events;
        if (s.fd >= 0 && (ev & EPOLLOUT || s.state == Session::kConnecting)) on_writable(i);
        if (s.fd >= 0 && s.state != Session::kConnecting && ev & (EPOLLIN | EPOLLERR | EPOLLHUP)) on_readable(i, now);
      }
    } while (n == int(evs.size()));
    send_due();
  }
  close(ep_);
}

void Client::connect_one(int i, const sockaddr_storage& addr, socklen_t len) {
  Session& s = ss_[size_t(i)];
  s.fd = socket(addr.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  ++open_;
  if (s.fd < 0) return end(i, std::string("socket: ") + std::strerror(errno));
  const int one = 1;
  setsockopt(s.fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (connect(s.fd, reinterpret_cast<const sockaddr*>(&addr), len) != 0 && errno != EINPROGRESS)
    return end(i, std::string("connect: ") + std::strerror(errno));
  epoll_event ev{EPOLLOUT, {}};
  ev.data.u32 = uint32_t(i);
  s.events = EPOLLOUT;
  epoll_ctl(ep_, EPOLL_CTL_ADD, s.fd, &ev);
}

void Client::watch(int i, uint32_t events) {
  Session& s = ss_[size_t(i)];
  if (s.events == events) return;
  epoll_event ev{events, {}};
  ev.data.u32 = uint32_t(i);
  s.events = events;
  epoll_ctl(ep_, EPOLL_CTL_MOD, s.fd, &ev);
}

void Client::on_writable(int i) {
  Session& s = ss_[size_t(i)];
  if (s.state == Session::kConnecting) {
    int err = 0;
    socklen_t l = sizeof err;
    getsockopt(s.fd, SOL_SOCKET, SO_ERROR, &err, &l);
    if (err) return end(i, std::string("connect: ") + std::strerror(err));
    std::string target = "/v1/stream?rate=16000&format=f32&lookahead=" + std::to_string(c_.lookahead);
    if (!c_.token.empty()) target += "&token=" + c_.token;
    const std::string req = ws::upgrade_request(c_.host, c_.port, target);
    s.state = Session::kUpgrading;
    watch(i, EPOLLIN);
    transmit(i, req.data(), req.size());
    return;
  }
  const ssize_t r = send(s.fd, s.out.data(), s.out.size(), MSG_NOSIGNAL);
  if (r < 0 && errno != EAGAIN && errno != EINTR) return end(i, std::string("send: ") + std::strerror(errno));
  s.out.erase(0, size_t(std::max<ssize_t>(r, 0)));
  if (!s.out.empty()) return;
  watch(i, EPOLLIN);
  if (s.stalled) due_.push({s.t0 + m_.due(s.next), i});
  s.stalled = false;
}

// One send if the socket takes it all (it nearly always does); what it does not take waits.
bool Client::transmit(int i, const char* p, size_t n) {
  Session& s = ss_[size_t(i)];
  if (s.out.empty()) {
    ssize_t r = send(s.fd, p, n, MSG_NOSIGNAL);
    if (r < 0 && errno != EAGAIN && errno != EINTR) {
      end(i, std::string("send: ") + std::strerror(errno));
      return false;
    }
    r = std::max<ssize_t>(r, 0);
    if (size_t(r) == n) return true;
    p += r;
    n -= size_t(r);
    watch(i, EPOLLIN | EPOLLOUT);
  }
  s.out.append(p, n);
  return true;
}

// Every chunk now due, earliest first; a session whose socket is still full waits for it.
void Client::send_due() {
  const auto now = Clock::now();
  while (!due_.empty() && due_.top().first <= now) {
    const int i = due_.top().second;
    due_.pop();
    Session& s = ss_[size_t(i)];
    if (s.fd < 0 || s.state != Session::kStreaming) continue;
    if (!s.out.empty()) {
      s.stalled = true;
      continue;
    }
    const std::string& msg = m_.chunk(s.next);
    s.sent_at.push_back(Clock::now());
    s.ended = ++s.next == m_.chunks;
    if (transmit(i, msg.data(), msg.size()) && !s.ended) due_.push({s.t0 + m_.due(s.next), i});
  }
}

void Client::on_readable(int i, Clock::time_point now) {
  Session& s = ss_[size_t(i)];
  const size_t keep = s.pend.size();
  std::memcpy(buf_.data(), s.pend.data(), keep);
  const ssize_t r = recv(s.fd, buf_.data() + keep, buf_.size() - keep, 0);
  if (r < 0) {
    if (errno != EAGAIN && errno != EINTR) end(i, std::string("recv: ") + std::strerror(errno));
    return;
  }
  if (r == 0) return end(i, s.state == Session::kUpgrading ? "closed before the upgrade" : "");
  const size_t n = keep + size_t(r);
  size_t off = 0;
  if (s.state == Session::kUpgrading) {
    const std::string_view v(reinterpret_cast<const char*>(buf_.data()), n);
    const size_t e = v.find("\r\n\r\n");
    if (e == std::string_view::npos) {
      if (n > 16384) return end(i, "upgrade response head over 16 KiB");
      s.pend.assign(buf_.data(), buf_.data() + n);
      return;
    }
    if (const std::string err = ws::check_upgrade_response(v.substr(0, e)); !err.empty()) return end(i, err);
    s.state = Session::kStreaming;
    s.t0 = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s.offset));
    s.sent_at.reserve(m_.chunks);
    due_.push({s.t0 + m_.due(0), i});
    off = e + 4;
  }
  off += parse_frames(i, buf_.data() + off, n - off, now);
  if (s.fd >= 0) s.pend.assign(buf_.data() + off, buf_.data() + n);
}

// Handles every complete frame in p[0..n); returns the bytes used.
size_t Client::parse_frames(int i, const uint8_t* p, size_t n, Clock::time_point now) {
  Session& s = ss_[size_t(i)];
  size_t off = 0;
  ws::Header h;
  while (s.fd >= 0 && ws::parse_header(p + off, n - off, h)) {
    if (h.masked) return end(i, "the server masked a frame"), 0;
    if (h.size + h.len > buf_.size()) return end(i, "a frame over 256 KiB"), 0;
    if (n - off < h.size + h.len) break;
    const uint8_t* pay = p + off + h.size;
    off += h.size + size_t(h.len);
    if (s.state == Session::kClosing) continue;  // nothing counts after the close
    if (h.op >= ws::kClose) {
      on_control(i, h, pay);
      continue;
    }
    if (h.op == ws::kText || h.op == ws::kBinary) {
      s.msg_op = h.op;
      s.head_n = 0;
      s.text.clear();
    } else if (h.op != ws::kCont || s.msg_op == 0) {
      return end(i, "bad opcode " + std::to_string(h.op)), 0;
    }
    const size_t take = std::min<size_t>(4 - s.head_n, h.len);
    std::memcpy(s.head + s.head_n, pay, take);
    s.head_n += take;
    if (s.msg_op == ws::kText && s.text.size() < 4096) s.text.append(reinterpret_cast<const char*>(pay), h.len);
    if (h.fin) on_message(i, now);
  }
  return off;
}

// Ping: pong with its payload; close: a close with its code back, then wait for the server's EOF.
void Client::on_control(int i, const ws::Header& h, const uint8_t* p) {
  std::string f;
  if (h.op == ws::kPing) ws::append_frame(f, ws::kPong, p, h.len);
  if (h.op == ws::kClose) {
    const int code = h.len >= 2 ? p[0] << 8 | p[1] : 1005;
    if (code != 1000 && !noted_)
      std::fprintf(stderr, "serve-bench: a session was closed with %d %.*s\n", code, int(h.len > 2 ? h.len - 2 : 0), p + 2);
    noted_ = noted_ || code != 1000;
    ss_[size_t(i)].state = Session::kClosing;
    ws::append_frame(f, ws::kClose, p, std::min<uint64_t>(h.len, 2));
  }
  if (!f.empty()) transmit(i, f.data(), f.size());
}

void Client::on_message(int i, Clock::time_point now) {
  Session& s = ss_[size_t(i)];
  if (s.msg_op == ws::kBinary && s.head_n == 4) {
    uint32_t k;
    std::memcpy(&k, s.head, 4);  // little-endian, as this machine
    on_frame(s, k, now);
  } else if (s.msg_op == ws::kText) {
    long n = -1;
    if (std::sscanf(s.text.c_str(), "{\"type\":\"done\",\"frames\":%ld}", &n) == 1) s.done_frames = n;
  }
  s.msg_op = 0;
}

// Frame k needs samples up to centre(k + K) + feature look-ahead; when was that one sent? (Not
// counted: frames that need the last chunk, flushed by the end message, or audio never sent.)
void Client::on_frame(Session& s, uint32_t k, Clock::time_point now) {
  if (long(k) != s.frames) ++out_of_order;
  ++s.frames;
  const long need = std::lround((k + c_.lookahead) * 16000.0 / c_.fps) + c_.feature_lookahead;
  const size_t chunk = size_t(std::max(0L, need)) / m_.per;
  if (chunk + (s.ended ? 1 : 0) < s.sent_at.size())
    delays_ms.push_back(std::chrono::duration<double, std::milli>(now - s.sent_at[chunk]).count());
}

// A session is over: failed if `error` says why (connect, upgrade, socket, protocol).
void Client::end(int i, const std::string& error) {
  Session& s = ss_[size_t(i)];
  if (!error.empty() && s.state != Session::kClosing) {  // after the close, a reset is no failure
    if (!noted_) std::fprintf(stderr, "serve-bench: session %d: %s\n", i, error.c_str());
    noted_ = true;
    ++failed;
  }
  if (s.state >= Session::kStreaming) {
    received += s.frames;
    if (s.done_frames < 0) ++no_done;
    else lost += s.done_frames - s.frames;
  }
  if (s.fd >= 0) close(s.fd);  // leaves the epoll set too
  s.fd = -1;
  --open_;
  s = Session{};  // its buffers are freed
  s.fd = -1;
}

}  // namespace serve_bench
