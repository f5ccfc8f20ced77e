// VMC protocol out (OSC over UDP, liblo): per frame one bundle of
//   /VMC/Ext/Root/Pos "root" p.x p.y p.z q.x q.y q.z q.w   (the root at the origin, identity)
//   /VMC/Ext/Bone/Pos NAME p.x p.y p.z q.x q.y q.z q.w      (every mapped humanoid bone, local)
//   /VMC/Ext/T time                                          (seconds since the first frame)
//   /VMC/Ext/OK 1                                            (model loaded)
// NAME is the Unity HumanBodyBones name, values are floats in Unity's frame (unity.hpp).
// liblo encodes the bundle; the sender's own UDP socket sends it (blocking for the CLI's
// stream, non-blocking for a server session, which must never wait on a socket).
// One sender per session (the CLI's stream, or a server session); not thread-safe.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "retarget/rig.hpp"
#include "retarget/unity.hpp"

namespace transgesture {

inline constexpr int kVmcDefaultPort = 39539;

struct VmcEndpoint {
  std::string host;
  int port = kVmcDefaultPort;
};

// "HOST", "HOST:PORT" or "[IPv6]:PORT"; port 1..65535. Throws Error naming `option` and the spec.
VmcEndpoint parse_vmc_endpoint(const std::string& spec, const std::string& option = "--vmc");

class VmcSender {
 public:
  // Frames of `skeleton` are sent as the humanoid `map` defines; `reference` (one frame, or
  // nullptr for the first frame sent) places the rest pose. Checks the map and resolves the
  // host now; throws Error if either fails. Keeps a copy of the skeleton. `nonblocking`:
  // the host must be an IP address (no name lookup) and Send never waits.
  VmcSender(const VmcEndpoint& to, const Skeleton& skeleton, const double* reference, HumanoidMap map,
            bool nonblocking = false);
  ~VmcSender();
  VmcSender(const VmcSender&) = delete;
  VmcSender& operator=(const VmcSender&) = delete;

  // Sends one frame's bundle; `time` in seconds. Blocking: throws Error when the send fails.
  // Non-blocking: false when the bundle was dropped (socket buffer full, or a send error).
  bool Send(const double* frame, double time);
  // One frame's bundle as OSC bytes (what Send sends).
  void Encode(const double* frame, double time, std::vector<char>& out);

 private:
  std::string where_;
  Skeleton skeleton_;
  HumanoidMap map_;
  std::unique_ptr<HumanoidRig> rig_;
  HumanoidPose pose_;
  std::vector<UnityBone> bones_;
  std::vector<char> bytes_;
  bool nonblocking_;
  int fd_ = -1;
  std::vector<char> address_;  // sockaddr of the target
};

}  // namespace transgesture
