// A VMC receiver for tests: a UDP socket on loopback collecting datagrams, and the OSC
// bundles of VMC decoded by liblo (messages checked for their paths and type tags).
#pragma once
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <lo/lo.h>

namespace transgesture::test {

struct VmcFrame {
  std::map<std::string, Eigen::Quaterniond> bones;  // name -> local rotation (Unity)
  std::map<std::string, Eigen::Vector3f> positions;
  float time = -1;
  int ok = -1;
  bool root = false;
};

// One OSC message of a bundle into `f`.
inline void decode_message(char* data, int32_t size, VmcFrame& f) {
  int result = 0;
  lo_message m = lo_message_deserialise(data, size, &result);
  ASSERT_NE(m, nullptr) << "liblo error " << result;
  const std::string path = lo_get_path(data, size);
  const std::string types = lo_message_get_types(m);
  lo_arg** a = lo_message_get_argv(m);
  if (path == "/VMC/Ext/Bone/Pos" || path == "/VMC/Ext/Root/Pos") {
    EXPECT_EQ(types, "sfffffff") << path;
    if (types == "sfffffff") {
      if (path == "/VMC/Ext/Root/Pos") {
        f.root = std::string(&a[0]->s) == "root";
      } else {
        f.positions[&a[0]->s] = {a[1]->f, a[2]->f, a[3]->f};
        f.bones[&a[0]->s] = Eigen::Quaterniond(a[7]->f, a[4]->f, a[5]->f, a[6]->f);  // w x y z
      }
    }
  } else if (path == "/VMC/Ext/T") {
    EXPECT_EQ(types, "f");
    f.time = a[0]->f;
  } else if (path == "/VMC/Ext/OK") {
    EXPECT_EQ(types, "i");
    f.ok = a[0]->i;
  } else {
    ADD_FAILURE() << "unexpected message " << path;
  }
  lo_message_free(m);
}

// An OSC bundle: "#bundle\0", a time tag, then (size, message) elements.
inline VmcFrame decode_bundle(std::vector<char>& d) {
  VmcFrame f;
  EXPECT_GE(d.size(), 16u);
  EXPECT_EQ(std::memcmp(d.data(), "#bundle", 8), 0);
  for (size_t at = 16; at + 4 <= d.size();) {
    uint32_t n;
    std::memcpy(&n, d.data() + at, 4);
    n = ntohl(n);
    if (at + 4 + n > d.size()) {
      ADD_FAILURE() << "truncated bundle";
      break;
    }
    decode_message(d.data() + at + 4, int32_t(n), f);
    at += 4 + n;
  }
  return f;
}

// A UDP receiver on 127.0.0.1 (ephemeral port) collecting datagrams on a thread until stopped.
class Receiver {
 public:
  Receiver() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    // Room for a whole clip's bundles: a server session sends them as fast as it makes frames,
    // and on a busy machine this thread may not run for a while (SO_RCVBUFFORCE past rmem_max).
    const int bytes = 4 << 20;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) != 0)
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { loop(); });
  }
  ~Receiver() { Stop(); ::close(fd_); }
  int Port() const { return port_; }
  // Stops once nothing has arrived for 0.5 s (everything sent is already queued on loopback).
  std::vector<std::vector<char>> Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return std::move(got_);
  }

 private:
  void loop() {
    std::vector<char> buf(65536);
    for (int idle = 0; !stop_ || idle < 5;) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) {
        idle += stop_ ? 1 : 0;
        continue;
      }
      idle = 0;
      const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
      if (n > 0) got_.emplace_back(buf.begin(), buf.begin() + n);
    }
  }
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::vector<std::vector<char>> got_;
};

}  // namespace transgesture::test
