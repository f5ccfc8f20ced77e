// VMC protocol sender over liblo.
#include "retarget/vmc.hpp"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <lo/lo.h>

#include "transgesture/error.hpp"

namespace transgesture {

VmcEndpoint parse_vmc_endpoint(const std::string& spec, const std::string& option) {
  const std::string where = option + " '" + spec + "'";
  VmcEndpoint e;
  std::string port;
  if (!spec.empty() && spec[0] == '[') {  // [IPv6]:PORT
    const size_t close = spec.find(']');
    if (close == std::string::npos) fail(where, "missing ']' after the IPv6 address");
    e.host = spec.substr(1, close - 1);
    if (close + 1 < spec.size()) {
      if (spec[close + 1] != ':') fail(where, "expected ':PORT' after ']'");
      port = spec.substr(close + 2);
      if (port.empty()) fail(where, "empty port after ':'");
    }
  } else {
    const size_t colon = spec.find(':');
    if (colon != std::string::npos && spec.find(':', colon + 1) != std::string::npos)
      fail(where, "write an IPv6 address in brackets, as [::1]:39539");
    e.host = spec.substr(0, colon);
    if (colon != std::string::npos) {
      port = spec.substr(colon + 1);
      if (port.empty()) fail(where, "empty port after ':' (omit ':' for the default port 39539)");
    }
  }
  if (e.host.empty()) fail(where, "expected HOST[:PORT], e.g. 127.0.0.1:39539");
  if (!port.empty()) {
    if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
      fail(where, "port '" + port + "' is not a number in 1..65535");
    e.port = std::stoi(port);
    if (e.port < 1 || e.port > 65535) fail(where, "port " + port + " is not in 1..65535");
  }
  return e;
}

VmcSender::VmcSender(const VmcEndpoint& to, const Skeleton& skeleton, const double* reference, HumanoidMap map,
                     bool nonblocking)
    : where_("VMC to " + to.host + ":" + std::to_string(to.port)),
      skeleton_(skeleton),
      map_(std::move(map)),
      nonblocking_(nonblocking) {
  if (reference) {
    rig_ = std::make_unique<HumanoidRig>(skeleton_, map_, reference);
  } else {  // checked now on the offsets; placed by the first frame sent
    std::vector<double> offsets(skeleton_.NumChannels());
    for (const Joint& j : skeleton_.joints) {
      const ChannelLayout l = channel_layout(j);
      for (int a = 0; a < 3; ++a)
        if (l.pos_col[a] >= 0) offsets[l.pos_col[a]] = j.offset[a];
    }
    HumanoidRig check(skeleton_, map_, offsets.data());
  }
  const std::string port = std::to_string(to.port);
  addrinfo hints{}, *found = nullptr;
  hints.ai_socktype = SOCK_DGRAM;
  if (nonblocking) hints.ai_flags = AI_NUMERICHOST;
  if (const int rc = ::getaddrinfo(to.host.c_str(), port.c_str(), &hints, &found); rc != 0)
    fail(where_, nonblocking && rc == EAI_NONAME ? std::string("the host must be an IP address")
                                                 : std::string("cannot resolve the host (") + gai_strerror(rc) + ")");
  const auto* a = reinterpret_cast<const char*>(found->ai_addr);
  address_.assign(a, a + found->ai_addrlen);
  fd_ = ::socket(found->ai_family, SOCK_DGRAM | SOCK_CLOEXEC | (nonblocking ? SOCK_NONBLOCK : 0), 0);
  ::freeaddrinfo(found);
  if (fd_ < 0) fail(where_, std::string("cannot open a UDP socket: ") + std::strerror(errno));
}

VmcSender::~VmcSender() {
  if (fd_ >= 0) ::close(fd_);
}

void VmcSender::Encode(const double* frame, double time, std::vector<char>& out) {
  if (!rig_) rig_ = std::make_unique<HumanoidRig>(skeleton_, map_, frame);
  rig_->Read(frame, pose_);
  unity_local_pose(*rig_, pose_, bones_);
  lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  auto add = [&](const char* path, lo_message m) { lo_bundle_add_message(bundle, path, m); };
  lo_message root = lo_message_new();
  lo_message_add_string(root, "root");
  for (float v : {0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f}) lo_message_add_float(root, v);
  add("/VMC/Ext/Root/Pos", root);
  for (const UnityBone& b : bones_) {
    lo_message m = lo_message_new();
    lo_message_add_string(m, human_bones()[b.bone].name.c_str());
    for (float v : b.position) lo_message_add_float(m, v);
    for (float v : b.rotation) lo_message_add_float(m, v);
    add("/VMC/Ext/Bone/Pos", m);
  }
  lo_message t = lo_message_new();
  lo_message_add_float(t, float(time));
  add("/VMC/Ext/T", t);
  lo_message ok = lo_message_new();
  lo_message_add_int32(ok, 1);
  add("/VMC/Ext/OK", ok);
  size_t size = lo_bundle_length(bundle);
  out.resize(size);
  lo_bundle_serialise(bundle, out.data(), &size);
  out.resize(size);
  lo_bundle_free_recursive(bundle);
}

bool VmcSender::Send(const double* frame, double time) {
  Encode(frame, time, bytes_);
  const auto* to = reinterpret_cast<const sockaddr*>(address_.data());
  ssize_t sent;
  do {
    sent = ::sendto(fd_, bytes_.data(), bytes_.size(), MSG_NOSIGNAL, to, socklen_t(address_.size()));
  } while (sent < 0 && errno == EINTR && !nonblocking_);
  if (sent == ssize_t(bytes_.size())) return true;
  if (nonblocking_) return false;
  fail(where_, std::string("send failed (") + (sent < 0 ? std::strerror(errno) : "short datagram") + ")");
}

}  // namespace transgesture
