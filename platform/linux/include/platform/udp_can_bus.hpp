// platform/udp_can_bus.hpp: CAN frames over UDP, for hardware-in-the-loop runs on any Linux
// host (emulated drives in another process or on another machine, no CAN hardware).
//
// Wire format: one datagram per frame, exactly 16 bytes, the SocketCAN `struct can_frame`
// layout in little-endian byte order (what a little-endian Linux host has in memory):
//
//   byte 0..3  can_id: 11/29-bit id | 0x80000000 EFF | 0x40000000 RTR | 0x20000000 ERR
//   byte 4     can_dlc 0..8
//   byte 5..7  0 (padding / reserved)
//   byte 8..15 data[0..7] (bytes beyond dlc are 0)
//
// The socket is bound to bind_address:bind_port and connected to peer_address:peer_port, so
// only the peer's datagrams are received; the frame I/O, filtering, stamping and error-frame
// handling are those of SocketCanBus (this class adopts the socket into one).
// Threading and ownership as SocketCanBus.
#pragma once

#include <cstdint>
#include <string>

#include "platform/socketcan_bus.hpp"

namespace poleslam::platform {

struct UdpCanConfig {
  std::string bind_address = "127.0.0.1";
  uint16_t bind_port = 0;  ///< 0: ephemeral (see local_port())
  std::string peer_address = "127.0.0.1";
  uint16_t peer_port = 0;  ///< must be set
  SocketCanConfig can;     ///< filters, error mask, timestamps (interface unused)
};

class UdpCanBus final : public hal::CanBus {
 public:
  /// @return kOk; kInvalidArgument (bad address / port); kIoError (last_errno()).
  hal::Status open(const UdpCanConfig& config);
  void close() { bus_.close(); }
  /// Re-targets the connected socket (UDP allows connect() again), e.g. once the peer's
  /// ephemeral port is known. @return kOk, kNotReady, kInvalidArgument, kIoError.
  hal::Status set_peer(const std::string& address, uint16_t port);
  uint16_t local_port() const { return local_port_; }

  hal::Status send(const hal::CanFrame& frame, uint32_t timeout_us) override {
    return bus_.send(frame, timeout_us);
  }
  hal::Status receive(hal::CanFrame* out, uint32_t timeout_us) override {
    return bus_.receive(out, timeout_us);
  }
  hal::CanBusState state() const override { return bus_.state(); }
  hal::CanBusStats stats() const override { return bus_.stats(); }
  int last_errno() const { return errno_ != 0 ? errno_ : bus_.last_errno(); }
  const SocketCanBus& core() const { return bus_; }

 private:
  SocketCanBus bus_;
  uint16_t local_port_ = 0;
  int errno_ = 0;
};

}  // namespace poleslam::platform
