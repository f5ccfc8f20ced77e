// The WebSocket sessions after their handshake: plain non-blocking sockets on one epoll per
// loop thread. Compute's kicks for many sessions cost one eventfd write; each wake-up sends
// all of a session's queued frames in one send. Beast does the HTTP upgrade only (ws_session.cpp).
#pragma once
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "server/compute.hpp"
#include "server/ws_frame.hpp"

namespace transgesture::server {

struct Context;
class WsLoop;

// One session: what compute sees (SessionCore) and its socket's state, owned by its loop.
class WsConn : public SessionCore, public std::enable_shared_from_this<WsConn> {
 public:
  WsConn(Context& ctx, WsLoop& loop, const StreamOptions& so, int rate, bool f32);
  ~WsConn() override;
  void Attach(int fd) { fd_ = fd; }  // the upgraded socket, before WsLoop::Adopt
  WsLoop& Loop() { return loop_; }
  void KickWriter() override;
  void ResumeRead() override;

 private:
  friend class WsLoop;
  enum class State { kOpen, kClosing, kClosed };  // kClosing: our close frame is queued or sent
  bool on_message(bool text, std::string_view msg);  // false: the session is closing
  bool on_text(std::string_view msg);
  bool on_audio(std::string_view msg);
  bool protocol_error(uint16_t code, const std::string& reason);
  Context& ctx_;
  WsLoop& loop_;
  int fd_ = -1;
  WsParser parser_;
  std::string wbuf_;   // framed bytes not yet taken by the kernel, from wpos_
  size_t wpos_ = 0;
  int64_t wframes_ = 0;  // frames in wbuf_
  std::string pong_;     // the latest ping's payload, while wbuf_ waits for the socket
  bool pong_due_ = false;
  State state_ = State::kOpen;
  bool peer_closed_ = false, reading_ = true, want_out_ = false, paused_ = false;
  // last_rx_: the last byte in or out (idle timeout); deadline_: cut off when set and past
  std::chrono::steady_clock::time_point last_rx_, deadline_{};
};

class WsLoop {
 public:
  explicit WsLoop(Context& ctx);
  ~WsLoop();  // closes every connection still open and joins the thread
  // Any thread. `early`: bytes the client sent after its upgrade request.
  void Adopt(std::shared_ptr<WsConn> c, std::string early);
  void Kick(std::shared_ptr<WsConn> c, uint8_t what);  // any thread
  static constexpr uint8_t kWrite = 1, kRead = 2, kAdopt = 4;

 private:
  struct Pending {
    std::shared_ptr<WsConn> c;
    uint8_t what;
    std::string early;
  };
  void run();
  void on_readable(WsConn& c);
  void process(WsConn& c);
  void flush(WsConn& c);
  void pong(WsConn& c, std::string_view payload);
  void start_close(WsConn& c, uint16_t code, std::string_view reason);
  void finish(WsConn& c);
  void gone(WsConn& c);
  void update_events(WsConn& c);
  void sweep();
  Context& ctx_;
  int ep_ = -1, efd_ = -1;
  std::mutex mu_;
  std::vector<Pending> pending_;  // guarded by mu_
  std::unordered_map<WsConn*, std::shared_ptr<WsConn>> conns_;  // loop thread only
  std::vector<std::shared_ptr<WsConn>> finished_;  // released at the end of the iteration
  std::vector<char> rbuf_;
  std::chrono::steady_clock::time_point now_, last_sweep_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace transgesture::server
