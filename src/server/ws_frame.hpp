// RFC 6455 framing, the server's side: client frames in (masked, possibly fragmented, control
// frames between the fragments), server frames out (unmasked, one frame per message). The
// parser is incremental (feed it whatever recv returned) and holds at most one message.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace transgesture::server {

enum class WsOp : uint8_t { kCont = 0, kText = 1, kBinary = 2, kClose = 8, kPing = 9, kPong = 10 };

struct WsEvent {
  enum Kind { kNone, kMessage, kPing, kPong, kClose, kError } kind = kNone;
  bool text = false;         // kMessage
  std::string_view payload;  // kMessage, kPing; valid until the next Feed or Next
  uint16_t code = 0;         // kClose: the peer's (1005: none given); kError: the one to close with
  std::string_view reason;   // kClose: the peer's; kError: why (static text)
};

class WsParser {
 public:
  explicit WsParser(size_t max_message) : max_(max_message) {}
  void Feed(const char* p, size_t n);
  // The next complete event, or kNone when it needs more bytes. After kError or kClose it
  // returns nothing more.
  WsEvent Next();
  size_t Buffered() const { return len_ - pos_; }

 private:
  WsEvent error(uint16_t code, std::string_view why);
  std::vector<char> in_;  // received bytes: in_[pos_, len_) not parsed yet
  size_t pos_ = 0, len_ = 0;
  std::string msg_;       // a fragmented message so far
  bool in_msg_ = false, msg_text_ = false, over_ = false;
  const size_t max_;
};

// Appends one unmasked frame with FIN set.
void ws_append_frame(std::string& out, WsOp op, std::string_view payload);
// Appends a close frame: the code (none when 1005) and at most 123 bytes of reason.
void ws_append_close(std::string& out, uint16_t code, std::string_view reason);

}  // namespace transgesture::server
