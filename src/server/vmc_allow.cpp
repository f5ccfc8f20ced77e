// The --vmc-allow list and the client's VMC target.
#include "server/vmc_allow.hpp"

#include <algorithm>

#include "transgesture/error.hpp"

namespace transgesture::server {

namespace {

// v4-mapped IPv6 (::ffff:a.b.c.d) compares as the IPv4 address it is.
asio::ip::address plain(const asio::ip::address& a) {
  if (a.is_v6() && a.to_v6().is_v4_mapped()) return asio::ip::make_address_v4(asio::ip::v4_mapped, a.to_v6());
  return a;
}

}  // namespace

VmcAllowList VmcAllowList::Parse(const std::string& list) {
  VmcAllowList out;
  size_t at = 0;
  while (at <= list.size() && !list.empty()) {
    const size_t comma = std::min(list.find(',', at), list.size());
    const std::string entry = list.substr(at, comma - at);
    at = comma + 1;
    const std::string where = "--vmc-allow entry '" + entry + "'";
    if (entry.empty()) fail(where, "is empty (entries are comma-separated, no spaces)");
    Rule r;
    std::string host = entry, port;
    bool has_port = false;
    const size_t colon = entry.rfind(':');
    const bool v6 = entry[0] == '[';
    if (v6) {
      const size_t close = entry.find(']');
      if (close == std::string::npos) fail(where, "missing ']' after the IPv6 address");
      host = entry.substr(1, close - 1);
      if (close + 1 < entry.size() && entry[close + 1] != ':') fail(where, "expected ':PORT' or ':*' after ']'");
      has_port = close + 1 < entry.size();
      if (has_port) port = entry.substr(close + 2);
    } else if (colon != std::string::npos) {
      host = entry.substr(0, colon);
      port = entry.substr(colon + 1);
      has_port = true;
    }
    if (!v6 && host.find(':') != std::string::npos) fail(where, "write an IPv6 address in brackets, as [::1]:39539");
    r.loopback = !v6 && host == "loopback";
    if (!r.loopback) {
      beast::error_code ec;
      r.address = plain(asio::ip::make_address(host, ec));
      if (ec) fail(where, "'" + host + "' is not an IP address (or 'loopback'); IPv6 goes in brackets");
      if (port.empty()) fail(where, "needs a port: HOST:PORT, or HOST:* for any");
    }
    if (has_port && port.empty()) fail(where, "empty port after ':' (a number, or * for any)");
    if (!port.empty() && port != "*") {
      if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) < 1 ||
          std::stoi(port) > 65535)
        fail(where, "port '" + port + "' is not '*' or a number in 1..65535");
      r.port = std::stoi(port);
    }
    out.rules_.push_back(r);
    if (comma == list.size()) break;
  }
  return out;
}

bool VmcAllowList::Allows(const asio::ip::address& address, int port) const {
  const asio::ip::address a = plain(address);
  for (const Rule& r : rules_) {
    if (r.port && r.port != port) continue;
    if (r.loopback ? a.is_loopback() : a == r.address) return true;
  }
  return false;
}

std::optional<VmcTarget> parse_vmc_target(const std::string& spec, std::string& why) {
  VmcTarget t;
  try {
    t.endpoint = parse_vmc_endpoint(spec, "vmc");
  } catch (const Error& e) {
    why = e.what();
    return std::nullopt;
  }
  beast::error_code ec;
  t.address = asio::ip::make_address(t.endpoint.host, ec);
  if (ec) {
    why = "vmc '" + spec + "': the host must be an IP address (the server does no name lookups)";
    return std::nullopt;
  }
  return t;
}

}  // namespace transgesture::server
