#include "platform/udp_can_bus.hpp"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <utility>

namespace poleslam::platform {

using hal::Status;

// The wire format is struct can_frame as a little-endian host holds it (see the header).
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "UDP CAN wire format assumes little endian");

namespace {
bool make_addr(const std::string& host, uint16_t port, sockaddr_in* out) {
  *out = sockaddr_in{};
  out->sin_family = AF_INET;
  out->sin_port = htons(port);
  return ::inet_pton(AF_INET, host.c_str(), &out->sin_addr) == 1;
}
}  // namespace

Status UdpCanBus::open(const UdpCanConfig& config) {
  bus_.close();
  errno_ = 0;
  local_port_ = 0;
  sockaddr_in local{}, peer{};
  if (!make_addr(config.bind_address, config.bind_port, &local)) return Status::kInvalidArgument;
  if (config.peer_port == 0 || !make_addr(config.peer_address, config.peer_port, &peer))
    return Status::kInvalidArgument;
  UniqueFd fd(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) {
    errno_ = errno;
    return Status::kIoError;
  }
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&local), sizeof(local)) != 0) {
    errno_ = errno;
    return Status::kIoError;
  }
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  if (::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&bound), &len) != 0) {
    errno_ = errno;
    return Status::kIoError;
  }
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&peer), sizeof(peer)) != 0) {
    errno_ = errno;
    return Status::kIoError;
  }
  const Status s = bus_.adopt(std::move(fd), config.can);
  if (s == Status::kOk) local_port_ = ntohs(bound.sin_port);
  return s;
}

Status UdpCanBus::set_peer(const std::string& address, uint16_t port) {
  if (!bus_.is_open()) return Status::kNotReady;
  sockaddr_in peer{};
  if (port == 0 || !make_addr(address, port, &peer)) return Status::kInvalidArgument;
  if (::connect(bus_.fd(), reinterpret_cast<const sockaddr*>(&peer), sizeof(peer)) != 0) {
    errno_ = errno;
    return Status::kIoError;
  }
  return Status::kOk;
}

}  // namespace poleslam::platform
