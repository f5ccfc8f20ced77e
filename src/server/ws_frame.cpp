#include "server/ws_frame.hpp"

#include <algorithm>
#include <cstring>

namespace transgesture::server {

namespace {

uint64_t big_endian(const unsigned char* p, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

void unmask(char* p, size_t n, const unsigned char* key) {
  for (size_t i = 0; i < n; ++i) p[i] = char(p[i] ^ char(key[i & 3]));
}

// Close codes a peer may send (RFC 6455 7.4).
bool valid_close_code(uint64_t c) {
  return (c >= 1000 && c <= 1003) || (c >= 1007 && c <= 1014) || (c >= 3000 && c <= 4999);
}

}  // namespace

void WsParser::Feed(const char* p, size_t n) {
  if (pos_ == len_) pos_ = len_ = 0;
  if (pos_ > 0 && len_ + n > in_.size()) {  // reuse the consumed front before growing
    std::memmove(in_.data(), in_.data() + pos_, len_ - pos_);
    len_ -= pos_, pos_ = 0;
  }
  if (len_ + n > in_.size()) in_.resize(std::max(len_ + n, 2 * in_.size()));
  std::memcpy(in_.data() + len_, p, n);
  len_ += n;
}

WsEvent WsParser::error(uint16_t code, std::string_view why) {
  over_ = true;
  WsEvent e;
  e.kind = WsEvent::kError;
  e.code = code;
  e.reason = why;
  return e;
}

// A loop, not recursion, over the fragments: a client may send any number of empty ones.
WsEvent WsParser::Next() {
  for (;;) {
    if (over_) return {};
    const size_t avail = len_ - pos_;
    if (avail < 2) return {};
    auto* p = reinterpret_cast<unsigned char*>(in_.data() + pos_);
    const bool fin = p[0] & 0x80, masked = p[1] & 0x80;
    const int op = p[0] & 0x0F;
    uint64_t len = p[1] & 0x7F;
    size_t head = 2;
    if (p[0] & 0x70) return error(1002, "reserved bits set");
    if (!masked) return error(1002, "client frames must be masked");
    const bool control = op & 0x8;
    if (control && (op > 10 || !fin || len > 125)) return error(1002, "bad control frame");
    if (!control && op > 2) return error(1002, "unknown opcode");
    if (op == 0 && !in_msg_) return error(1002, "continuation frame outside a message");
    if ((op == 1 || op == 2) && in_msg_) return error(1002, "new message inside a fragmented one");
    if (len >= 126) {
      head = len == 126 ? 4 : 10;
      if (avail < head) return {};
      len = big_endian(p + 2, int(head - 2));
      if (len >> 63) return error(1002, "frame length out of range");
    }
    if (!control && (in_msg_ ? msg_.size() : 0) + len > max_) return error(1009, "message too big");
    if (avail < head + 4 + len) return {};
    char* data = reinterpret_cast<char*>(p + head + 4);
    unmask(data, size_t(len), p + head);
    pos_ += head + 4 + size_t(len);
    const std::string_view body(data, size_t(len));
    WsEvent e;
    if (op == 9 || op == 10) {
      e.kind = op == 9 ? WsEvent::kPing : WsEvent::kPong;
      e.payload = body;
      return e;
    }
    if (op == 8) {
      if (len == 1) return error(1002, "close frame of one byte");
      e.kind = WsEvent::kClose;
      e.code = 1005;
      if (len >= 2) {
        const uint64_t c = big_endian(p + head + 4, 2);
        if (!valid_close_code(c)) return error(1002, "invalid close code");
        e.code = uint16_t(c);
        e.reason = body.substr(2);
      }
      over_ = true;
      return e;
    }
    if (op != 0 && fin) {  // the usual case: one frame, read in place
      e.kind = WsEvent::kMessage;
      e.text = op == 1;
      e.payload = body;
      return e;
    }
    if (op != 0) msg_.clear(), in_msg_ = true, msg_text_ = op == 1;
    msg_.append(body);
    if (!fin) continue;
    in_msg_ = false;
    e.kind = WsEvent::kMessage;
    e.text = msg_text_;
    e.payload = msg_;
    return e;
  }
}

void ws_append_frame(std::string& out, WsOp op, std::string_view payload) {
  const size_t n = payload.size();
  out.push_back(char(0x80 | uint8_t(op)));
  if (n < 126) {
    out.push_back(char(n));
  } else if (n < 65536) {
    out.push_back(char(126));
    out.push_back(char(n >> 8));
    out.push_back(char(n & 0xFF));
  } else {
    out.push_back(char(127));
    for (int s = 56; s >= 0; s -= 8) out.push_back(char((uint64_t(n) >> s) & 0xFF));
  }
  out.append(payload);
}

void ws_append_close(std::string& out, uint16_t code, std::string_view reason) {
  std::string body;
  if (code != 1005) {
    body.push_back(char(code >> 8));
    body.push_back(char(code & 0xFF));
    body.append(reason.substr(0, 123));
  }
  ws_append_frame(out, WsOp::kClose, body);
}

}  // namespace transgesture::server
