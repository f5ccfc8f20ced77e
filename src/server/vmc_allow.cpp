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

// An entry's host and port text: "[v6]:PORT", "HOST:PORT", or "HOST" (no port).
struct EntryParts {
  std::string host, port;
  bool has_port = false, v6 = false;
};

EntryParts split_entry(const std::string& entry, const std::string& where) {
  EntryParts e{entry, "", false, entry[0] == '['};
  if (e.v6) {
    const size_t close = entry.find(']');
    if (close == std::string::npos) fail(where, "missing ']' after the IPv6 address");
    e.host = entry.substr(1, close - 1);
    if (close + 1 < entry.size() && entry[close + 1] != ':') fail(where, "expected ':PORT' or ':*' after ']'");
    e.has_port = close + 1 < entry.size();
    if (e.has_port) e.port = entry.substr(close + 2);
  } else if (const size_t colon = entry.rfind(':'); colon != std::string::npos) {
    e.host = entry.substr(0, colon);
    e.port = entry.substr(colon + 1);
    e.has_port = true;
  }
  if (!e.v6 && e.host.find(':') != std::string::npos) fail(where, "write an IPv6 address in brackets, as [::1]:39539");
  return e;
}

// "*" or "" -> 0 (any port), else 1..65535.
int parse_port(const std::string& port, const std::string& where) {
  if (port.empty() || port == "*") return 0;
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) < 1 ||
      std::stoi(port) > 65535)
    fail(where, "port '" + port + "' is not '*' or a number in 1..65535");
  return std::stoi(port);
}

}  // namespace

VmcAllowList::Rule VmcAllowList::parse_rule(const std::string& entry) {
  const std::string where = "--vmc-allow entry '" + entry + "'";
  if (entry.empty()) fail(where, "is empty (entries are comma-separated, no spaces)");
  const EntryParts e = split_entry(entry, where);
  Rule r;
  r.loopback = !e.v6 && e.host == "loopback";
  if (!r.loopback) {
    beast::error_code ec;
    r.address = plain(asio::ip::make_address(e.host, ec));
    if (ec) fail(where, "'" + e.host + "' is not an IP address (or 'loopback'); IPv6 goes in brackets");
    if (e.port.empty()) fail(where, "needs a port: HOST:PORT, or HOST:* for any");
  }
  if (e.has_port && e.port.empty()) fail(where, "empty port after ':' (a number, or * for any)");
  r.port = parse_port(e.port, where);
  return r;
}

VmcAllowList VmcAllowList::Parse(const std::string& list) {
  VmcAllowList out;
  if (list.empty()) return out;
  for (size_t at = 0;;) {
    const size_t comma = std::min(list.find(',', at), list.size());
    out.rules_.push_back(parse_rule(list.substr(at, comma - at)));
    if (comma == list.size()) return out;
    at = comma + 1;
  }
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
