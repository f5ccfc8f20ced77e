// The WebSocket wire format (RFC 6455) as far as a benchmark client needs it: the upgrade
// request and its response, masked client frames, and the header of server frames.
#pragma once
#include <cctype>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace ws {

enum Op : uint8_t { kCont = 0, kText = 1, kBinary = 2, kClose = 8, kPing = 9, kPong = 10 };

// A fixed key: the one of RFC 6455's example, so the accept value the server must send is known
// (it is SHA-1 based) without a SHA-1 here. Enough for a benchmark; a real client draws a key.
inline constexpr std::string_view kKey = "dGhlIHNhbXBsZSBub25jZQ==";
inline constexpr std::string_view kAccept = "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=";
inline constexpr uint8_t kMask[4] = {0x37, 0xfa, 0x21, 0x3d};  // fixed too (RFC: should vary)

inline std::string upgrade_request(std::string_view host, int port, std::string_view target) {
  std::string r = "GET ";
  r.append(target).append(" HTTP/1.1\r\nHost: ").append(host).append(":").append(std::to_string(port));
  r.append("\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: ").append(kKey);
  r.append("\r\nSec-WebSocket-Version: 13\r\n\r\n");
  return r;
}

// The response head (up to and without the blank line): "" if it is a 101 with the right
// Sec-WebSocket-Accept (header names case-insensitive), else what is wrong.
inline std::string check_upgrade_response(std::string_view head) {
  if (head.substr(0, 12) != "HTTP/1.1 101") return "no 101: " + std::string(head.substr(0, head.find('\r')));
  std::string lower(head);
  for (char& ch : lower) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  const size_t at = lower.find("\r\nsec-websocket-accept:");
  if (at == std::string::npos) return "101 without Sec-WebSocket-Accept";
  size_t v = at + 23;
  while (v < head.size() && (head[v] == ' ' || head[v] == '\t')) ++v;
  if (head.substr(v, kAccept.size()) != kAccept) return "wrong Sec-WebSocket-Accept";
  return "";
}

// Appends one masked client frame (FIN set) carrying `payload`.
inline void append_frame(std::string& out, Op op, const void* payload, size_t n) {
  out.push_back(char(0x80 | op));
  if (n < 126) {
    out.push_back(char(0x80 | n));
  } else if (n < 65536) {
    out.push_back(char(0x80 | 126));
    for (int s = 8; s >= 0; s -= 8) out.push_back(char(n >> s));
  } else {
    out.push_back(char(0x80 | 127));
    for (int s = 56; s >= 0; s -= 8) out.push_back(char(uint64_t(n) >> s));
  }
  out.append(reinterpret_cast<const char*>(kMask), 4);
  const auto* p = static_cast<const uint8_t*>(payload);
  for (size_t i = 0; i < n; ++i) out.push_back(char(p[i] ^ kMask[i & 3]));
}

struct Header {
  bool fin = false, masked = false;
  uint8_t op = 0;
  size_t size = 0;     // header bytes
  uint64_t len = 0;    // payload bytes
};

// The header at p[0..n), or false if it is not all there yet.
inline bool parse_header(const uint8_t* p, size_t n, Header& h) {
  if (n < 2) return false;
  h.fin = p[0] & 0x80;
  h.op = p[0] & 0x0f;
  h.masked = p[1] & 0x80;
  h.len = p[1] & 0x7f;
  h.size = 2;
  const int ext = h.len == 126 ? 2 : h.len == 127 ? 8 : 0;
  if (ext) {
    if (n < size_t(2 + ext)) return false;
    h.len = 0;
    for (int i = 0; i < ext; ++i) h.len = (h.len << 8) | p[2 + i];
    h.size += size_t(ext);
  }
  if (h.masked) {
    if (n < h.size + 4) return false;
    h.size += 4;
  }
  return true;
}

}  // namespace ws
