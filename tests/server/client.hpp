// Test support for the server: runs the real `transgesture serve` as a child process on a
// free loopback port, and small blocking Beast clients for HTTP and WebSocket.
#pragma once
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "model/model_file.hpp"
#include "server/beast.hpp"
#include "support/temp_dir.hpp"
#include "transgesture/audio.hpp"

namespace transgesture::test {

using namespace net;

// A small untrained model (deterministic weights) in `dir`.
inline std::filesystem::path make_test_model(const std::filesystem::path& dir, int hidden = 32) {
  ModelConfig c;
  c.hidden = hidden;
  const auto p = dir / "model.safetensors";
  if (!std::filesystem::exists(p)) save_model(p, untrained_model(c, 1));
  return p;
}

// `seconds` of the committed real-speech fixture (2.8 s, repeated as needed), 16 kHz.
inline Audio speech(double seconds) {
  const Audio clip = read_audio(std::filesystem::path(TG_TEST_DATA) / "mfcc/speech_16k.wav");
  Audio a{clip.sample_rate, {}};
  a.samples.resize(size_t(seconds * a.sample_rate));
  for (size_t i = 0; i < a.samples.size(); ++i) a.samples[i] = clip.samples[i % clip.samples.size()];
  return a;
}

inline std::string to_s16le(const std::vector<float>& x) {
  std::string b(x.size() * 2, '\0');
  for (size_t i = 0; i < x.size(); ++i) {
    const int16_t v = int16_t(std::clamp(std::lround(x[i] * 32768.0), -32768L, 32767L));
    std::memcpy(b.data() + 2 * i, &v, 2);
  }
  return b;
}

// `transgesture serve ARGS --port 0`, its port read from the "listening on" line.
class ServerProcess {
 public:
  explicit ServerProcess(const std::string& args, const std::string& program = TG_CLI_PATH) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], 1);
      ::close(out[0]);
      const std::string cmd = "exec '" + program + "' " + args;
      ::execl("/bin/sh", "sh", "-c", cmd.c_str(), (char*)nullptr);
      ::_exit(127);
    }
    ::close(out[1]);
    out_ = ::fdopen(out[0], "r");
    char line[512];
    while (std::fgets(line, sizeof line, out_)) {
      const std::string s(line);
      const auto at = s.find("listening on http://");
      if (at == std::string::npos) continue;
      const auto colon = s.find(':', at + 20);
      port_ = std::stoi(s.substr(colon + 1));
      return;
    }
    throw std::runtime_error("serve did not start: " + args);
  }
  ~ServerProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_) std::fclose(out_);
  }
  int Port() const { return port_; }
  pid_t Pid() const { return pid_; }
  void Signal(int sig) { ::kill(pid_, sig); }
  // Waits for the process (up to `seconds`, then SIGKILL); its exit status, or -1.
  int Wait(double seconds = 30) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int st = 0;
    while (::waitpid(pid_, &st, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > end) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &st, 0);
        pid_ = -1;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  // Resident set size in kB (/proc/PID/status VmRSS).
  long RssKb() const {
    FILE* f = std::fopen(("/proc/" + std::to_string(pid_) + "/status").c_str(), "r");
    char line[256];
    long kb = -1;
    while (f && std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "VmRSS: %ld", &kb) == 1) break;
    if (f) std::fclose(f);
    return kb;
  }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  int port_ = 0;
};

struct HttpResult {
  int status = 0;
  std::string body, content_type;
};

inline HttpResult http_request(int port, http::verb verb, const std::string& target, const std::string& body = {},
                               const std::string& auth = {}) {
  asio::io_context ioc;
  beast::tcp_stream s(ioc);
  s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), uint16_t(port)));
  http::request<http::string_body> req(verb, target, 11);
  req.set(http::field::host, "127.0.0.1");
  if (!auth.empty()) req.set(http::field::authorization, auth);
  req.body() = body;
  req.prepare_payload();
  http::write(s, req);
  beast::flat_buffer buf;
  http::response_parser<http::string_body> p;
  p.body_limit(1u << 30);
  http::read(s, buf, p);
  HttpResult r;
  r.status = int(p.get().result_int());
  r.body = p.get().body();
  r.content_type = std::string(p.get()[http::field::content_type]);
  beast::error_code ec;
  s.socket().shutdown(tcp::socket::shutdown_both, ec);
  return r;
}
inline HttpResult http_get(int port, const std::string& target, const std::string& auth = {}) {
  return http_request(port, http::verb::get, target, {}, auth);
}

// A WebSocket client. Connect() returns 101, or the HTTP status the server declined with.
class WsClient {
 public:
  struct Message {
    bool binary = false;
    std::string data;
  };

  int Connect(int port, const std::string& target, int rcvbuf = 0, const std::string& auth = {}) {
    tcp::socket& sock = beast::get_lowest_layer(ws_).socket();
    sock.open(tcp::v4());
    if (rcvbuf) sock.set_option(asio::socket_base::receive_buffer_size(rcvbuf));
    sock.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), uint16_t(port)));
    sock.set_option(tcp::no_delay(true));  // audio then end: no Nagle wait between them
    if (!auth.empty())
      ws_.set_option(websocket::stream_base::decorator(
          [auth](websocket::request_type& r) { r.set(http::field::authorization, auth); }));
    ws_.read_message_max(64u << 20);
    websocket::response_type res;
    beast::error_code ec;
    ws_.handshake(res, "127.0.0.1", target, ec);
    if (ec == websocket::error::upgrade_declined) return declined_status(port, target, auth);
    if (ec) {
      std::fprintf(stderr, "WsClient: handshake to %s failed: %s\n", target.c_str(), ec.message().c_str());
      return -1;
    }
    return int(res.result_int());
  }
  void SendAudio(const std::string& s16le) {
    ws_.binary(true);
    ws_.write(asio::buffer(s16le));
  }
  void SendText(const std::string& s) {
    ws_.text(true);
    ws_.write(asio::buffer(s));
  }
  // Messages (text when `binary` is false) as client frames in one write, so that the server
  // receives them together: no scheduling gap between them for it to act in.
  void SendTogether(const std::vector<Message>& msgs) {
    std::string wire;
    for (const Message& m : msgs) {
      wire += char(0x80 | (m.binary ? 0x2 : 0x1));  // FIN, opcode
      const size_t n = m.data.size();
      if (n < 126) {
        wire += char(0x80 | n);  // masked (as every client frame must be), 7-bit length
      } else {
        if (n > 0xffff) throw std::invalid_argument("SendTogether: messages of up to 64 KiB");
        wire += char(0x80 | 126), wire += char(n >> 8), wire += char(n & 0xff);
      }
      const char key[4] = {0x12, 0x34, 0x56, 0x78};
      wire.append(key, 4);
      for (size_t i = 0; i < n; ++i) wire += char(m.data[i] ^ key[i % 4]);
    }
    asio::write(beast::get_lowest_layer(ws_).socket(), asio::buffer(wire));
  }
  // The next message, or nullopt once the server closed (CloseCode() then says how).
  std::optional<Message> Read() {
    beast::flat_buffer b;
    beast::error_code ec;
    ws_.read(b, ec);
    if (ec) {
      closed_ = true;
      return std::nullopt;
    }
    return Message{ws_.got_binary(), beast::buffers_to_string(b.data())};
  }
  // Every message until the close.
  std::vector<Message> ReadAll() {
    std::vector<Message> v;
    while (auto m = Read()) v.push_back(std::move(*m));
    return v;
  }
  int CloseCode() const { return closed_ ? int(ws_.reason().code) : -1; }
  std::string CloseReason() const { return std::string(ws_.reason().reason.c_str()); }
  void Abort() {  // vanish: no close handshake
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }
  websocket::stream<beast::tcp_stream>& Raw() { return ws_; }

 private:
  // Beast 1.74 does not fill the response of a declined handshake: the same upgrade request
  // again, by hand, for its status.
  static int declined_status(int port, const std::string& target, const std::string& auth) {
    asio::io_context ioc;
    beast::tcp_stream s(ioc);
    s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), uint16_t(port)));
    http::request<http::empty_body> req(http::verb::get, target, 11);
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::connection, "Upgrade");
    req.set(http::field::upgrade, "websocket");
    req.set(http::field::sec_websocket_version, "13");
    req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
    if (!auth.empty()) req.set(http::field::authorization, auth);
    http::write(s, req);
    beast::flat_buffer buf;
    http::response<http::string_body> res;
    http::read(s, buf, res);
    return int(res.result_int());
  }

  asio::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_{ioc_};
  bool closed_ = false;
};

}  // namespace transgesture::test
