#include "natnet/net.hpp"

#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <memory>
#include <stdexcept>

#include <boost/asio/ip/address.hpp>

namespace hoverlink::natnet {

boost::asio::ip::address_v4 parse_ipv4(const std::string& text, const char* what) {
  boost::system::error_code ec;
  auto a = boost::asio::ip::make_address_v4(text, ec);
  if (ec) {
    throw std::runtime_error(std::string(what) + ": \"" + text + "\" is not an IPv4 address");
  }
  return a;
}

boost::asio::ip::address_v4 resolve_interface(const std::string& name) {
  if (name.empty()) {
    return boost::asio::ip::address_v4::any();
  }
  boost::system::error_code ec;
  auto a = boost::asio::ip::make_address_v4(name, ec);
  if (!ec) {
    return a;
  }
  if (if_nametoindex(name.c_str()) == 0) {
    throw std::runtime_error("interface \"" + name +
                             "\" does not exist (give its name, e.g. eth0, or an IPv4 address)");
  }
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) {
    throw std::runtime_error("interface \"" + name + "\": getifaddrs failed");
  }
  std::unique_ptr<ifaddrs, decltype(&freeifaddrs)> guard(list, &freeifaddrs);
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr != nullptr && i->ifa_addr->sa_family == AF_INET && name == i->ifa_name) {
      const auto* sin = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
      return boost::asio::ip::address_v4(ntohl(sin->sin_addr.s_addr));
    }
  }
  throw std::runtime_error("interface \"" + name + "\" has no IPv4 address");
}

}  // namespace hoverlink::natnet
