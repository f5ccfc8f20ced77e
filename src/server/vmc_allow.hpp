// Where `serve` may send VMC (UDP): the operator's allow-list (--vmc-allow), so a network
// client can never make the server send datagrams anywhere else. Addresses only, no names:
// a request never causes a name lookup.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "retarget/vmc.hpp"
#include "server/beast.hpp"

namespace transgesture::server {

class VmcAllowList {
 public:
  // Comma-separated entries: IPv4:PORT, [IPv6]:PORT, either with ':*' (any port), and
  // `loopback` (127.0.0.0/8 and ::1, any port; `loopback:PORT` for one). Empty: VMC off.
  // Throws Error naming --vmc-allow and the entry.
  static VmcAllowList Parse(const std::string& list);
  bool Empty() const { return rules_.empty(); }
  bool Allows(const asio::ip::address& a, int port) const;

 private:
  struct Rule {
    bool loopback = false;
    asio::ip::address address;
    int port = 0;  // 0: any
  };
  static Rule parse_rule(const std::string& entry);  // one entry, or an Error naming it
  std::vector<Rule> rules_;
};

// A client's ?vmc=HOST[:PORT]: nullopt and `why` unless HOST is an IP address.
struct VmcTarget {
  VmcEndpoint endpoint;
  asio::ip::address address;
};
std::optional<VmcTarget> parse_vmc_target(const std::string& spec, std::string& why);

}  // namespace transgesture::server
