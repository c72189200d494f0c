// Who may use the viewer: token, Host and Origin checks, what a listening address exposes.
#include "access.h"

#include <algorithm>
#include <cstdio>
#include <random>

#include "fvr/error.h"

namespace fvr::server {

namespace ip = boost::asio::ip;

namespace {

// IPv4-mapped IPv6 (::ffff:a.b.c.d) as the IPv4 address it stands for.
ip::address unmapped(const ip::address& a) {
  if (a.is_v6() && a.to_v6().is_v4_mapped()) return ip::make_address_v4(ip::v4_mapped, a.to_v6());
  return a;
}

bool iequal(std::string_view a, std::string_view b) {
  const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c + 32) : c; };
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(),
                                            [&](char x, char y) { return lower(x) == lower(y); });
}

}  // namespace

std::string make_token() {
  std::random_device device;
  std::string token;
  for (int i = 0; i < 4; ++i) {
    char hex[9];
    std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(device()));
    token += hex;
  }
  return token;
}

bool same_secret(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ |= static_cast<unsigned char>(a[i] ^ b[i]);
  return differ == 0;
}

std::optional<std::string_view> query_value(std::string_view target, std::string_view name) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return std::nullopt;
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view item = query.substr(0, amp);
    const auto eq = item.find('=');
    if (item.substr(0, eq) == name)
      return eq == std::string_view::npos ? std::string_view() : item.substr(eq + 1);
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return std::nullopt;
}

std::string_view target_path(std::string_view target) {
  return target.substr(0, target.find('?'));
}

ip::address parse_listen_address(const std::string& host) {
  boost::system::error_code ec;
  const ip::address a = ip::make_address(host, ec);
  if (ec)
    throw UsageError("--host: '" + host +
                     "' is not an IP address (127.0.0.1 or ::1 for this machine only)");
  return a;
}

std::string url_host(const ip::address& address) {
  const ip::address a = unmapped(address);
  if (a.is_v4()) return a.to_string();
  std::string text;
  for (char c : a.to_string()) text += c == '%' ? std::string("%25") : std::string(1, c);
  return "[" + text + "]";
}

std::string exposure(const ip::address& address) {
  const ip::address a = unmapped(address);
  if (a.is_loopback()) return {};
  if (a.is_unspecified()) return "all interfaces (" + address.to_string() + ")";
  return address.to_string() + ", which is not a loopback address";
}

ip::address reachable_address(const ip::address& listening) {
  const ip::address a = unmapped(listening);
  if (!a.is_unspecified()) return a;
  return a.is_v4() ? ip::address(ip::address_v4::loopback())
                   : ip::address(ip::address_v6::loopback());
}

HostPolicy::HostPolicy(const ip::address& listening, int port) : port_(port) {
  std::vector<std::string> names{"127.0.0.1", "localhost", "[::1]"};
  if (!unmapped(listening).is_unspecified()) names.push_back(url_host(listening));
  for (const std::string& n : names) {
    fixed_.push_back(n + ":" + std::to_string(port));
    if (port == 80) fixed_.push_back(n);
  }
}

std::vector<std::string> HostPolicy::hosts(const ip::address& local) const {
  std::vector<std::string> h = fixed_;
  h.push_back(url_host(local) + ":" + std::to_string(port_));
  if (port_ == 80) h.push_back(url_host(local));
  return h;
}

bool HostPolicy::host_allowed(std::string_view host, const ip::address& local) const {
  const auto h = hosts(local);
  return std::any_of(h.begin(), h.end(), [&](const std::string& a) { return iequal(host, a); });
}

bool HostPolicy::origin_allowed(std::string_view origin, const ip::address& local) const {
  constexpr std::string_view scheme = "http://";
  if (origin.size() <= scheme.size() || !iequal(origin.substr(0, scheme.size()), scheme))
    return false;
  return host_allowed(origin.substr(scheme.size()), local);
}

}  // namespace fvr::server
