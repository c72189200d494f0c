// Who may use the viewer: the secret token of the printed URL, the Host and Origin a request
// must carry (against DNS rebinding and cross-site WebSocket hijacking), and what a listening
// address exposes.
#pragma once

#include <boost/asio/ip/address.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fvr::server {

// 128 random bits from std::random_device, as 32 hexadecimal digits.
std::string make_token();

// Equality whose time depends only on the lengths, not on where the strings differ.
bool same_secret(std::string_view a, std::string_view b);

// The value of `name` in the query of a request target ("/ws?token=abc" -> "abc").
std::optional<std::string_view> query_value(std::string_view target, std::string_view name);

// The target without its query ("/ws?token=abc" -> "/ws").
std::string_view target_path(std::string_view target);

// The address of --host; throws fvr::UsageError for anything but an IPv4 or IPv6 literal.
boost::asio::ip::address parse_listen_address(const std::string& host);

// An address as a URL writes it: IPv6 in brackets, IPv4-mapped IPv6 as IPv4.
std::string url_host(const boost::asio::ip::address& address);

// What listening on the address exposes, for a warning: empty for a loopback address.
std::string exposure(const boost::asio::ip::address& address);

// The address to print in the URL and to test with: loopback for an unspecified address.
boost::asio::ip::address reachable_address(const boost::asio::ip::address& listening);

// The Host header values the server answers to: 127.0.0.1, localhost, [::1], the listening
// address and the address a connection arrived at, each with the port (and without it on
// port 80, as browsers send it).
class HostPolicy {
 public:
  HostPolicy(const boost::asio::ip::address& listening, int port);
  // The hosts for a connection that arrived at `local` (its local endpoint's address).
  std::vector<std::string> hosts(const boost::asio::ip::address& local) const;
  // The Host header is one of hosts(local), ASCII case ignored.
  bool host_allowed(std::string_view host, const boost::asio::ip::address& local) const;
  // The Origin header is exactly "http://" and one of hosts(local), ASCII case ignored.
  bool origin_allowed(std::string_view origin, const boost::asio::ip::address& local) const;

 private:
  std::vector<std::string> fixed_;
  int port_;
};

}  // namespace fvr::server
