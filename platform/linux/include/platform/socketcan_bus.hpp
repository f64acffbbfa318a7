// platform/socketcan_bus.hpp: hal::CanBus over a Linux SocketCAN CAN_RAW socket.
//
// The frame I/O works on any socket that carries one `struct can_frame` (16 bytes) per
// datagram: open() creates the real PF_CAN socket; adopt() takes any other such socket (a Unix
// SOCK_SEQPACKET socketpair for tests on hosts without AF_CAN, a connected UDP socket for
// hardware-in-the-loop, see udp_can_bus.hpp), and every receive/send path is the same code.
//
// Receive timestamps: the kernel stamps each frame on arrival (SO_TIMESTAMP) in CLOCK_REALTIME.
// They are converted to CLOCK_MONOTONIC (the hal time base) by subtracting the realtime-to-
// monotonic offset sampled right after the read; the result is clamped to [previous stamp,
// now] so an NTP step between arrival and conversion cannot produce a stamp from the future
// or a backwards one. Without a kernel stamp (option off, socket type without support) the
// frame is stamped with CLOCK_MONOTONIC when read.
//
// Filters: applied by the kernel (CAN_RAW_FILTER, PF_CAN only) and always again in user space,
// so a substitute socket filters exactly like the real one. Error frames are requested with
// CAN_RAW_ERR_FILTER (error_mask) and delivered to the caller (CanFrame::is_error()); they drive
// state(): warning / passive from controller errors, kBusOff on CAN_ERR_BUSOFF, back to
// kErrorActive on CAN_ERR_RESTARTED, CAN_ERR_CRTL_ACTIVE or any received data frame. While
// bus-off, send() fails fast with kBusOff.
//
// Threading: one receiving thread and one sending thread may use the bus concurrently;
// stats()/state() from any thread. Not copyable; owns its socket.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "hal/can_bus.hpp"
#include "platform/unique_fd.hpp"

namespace poleslam::platform {

/// SocketCAN filter semantics: a frame passes when (frame.id & mask) == (id & mask), id and
/// mask including the hal flag bits (kExtendedFlag, kRtrFlag); invert negates the match.
struct CanIdFilter {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool invert = false;
  /// Matches one standard (11-bit) data frame id: EFF and RTR must be clear.
  static CanIdFilter standard(uint32_t id11, uint32_t mask11 = 0x7FF) {
    return {id11 & 0x7FF, (mask11 & 0x7FF) | hal::CanFrame::kExtendedFlag | hal::CanFrame::kRtrFlag,
            false};
  }
};

/// True when `id` (with flags) passes the filter list (an empty list passes everything).
bool can_filters_pass(const std::vector<CanIdFilter>& filters, uint32_t id);

struct SocketCanConfig {
  std::string interface = "can0";
  std::vector<CanIdFilter> filters;  ///< empty: every data frame
  uint32_t error_mask = 0x1FF;       ///< CAN_ERR_* classes delivered; 0: no error frames
  bool kernel_timestamps = true;
  int receive_buffer_bytes = 0;  ///< SO_RCVBUF; 0 keeps the kernel default
};

class SocketCanBus final : public hal::CanBus {
 public:
  SocketCanBus() = default;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  /// Opens PF_CAN/SOCK_RAW/CAN_RAW on config.interface.
  /// @return kOk; kUnsupported when the kernel has no AF_CAN (EAFNOSUPPORT / EPROTONOSUPPORT);
  ///         kInvalidArgument for an unknown interface; kIoError otherwise (last_errno()).
  hal::Status open(const SocketCanConfig& config);

  /// Uses an already connected datagram socket carrying struct can_frame (substitute path).
  /// CAN-specific socket options are not applied; filters still are (in user space).
  /// @return kOk, kInvalidArgument (bad fd), kIoError.
  hal::Status adopt(UniqueFd fd, const SocketCanConfig& config);

  void close();
  bool is_open() const { return fd_.valid(); }

  hal::Status send(const hal::CanFrame& frame, uint32_t timeout_us) override;
  /// @return kOk; kTimeout; kDisconnected (peer closed / interface down); kIoError.
  /// Datagrams of the wrong size and frames the filters reject are dropped and counted
  /// (rx_errors / filtered()) while waiting continues.
  hal::Status receive(hal::CanFrame* out, uint32_t timeout_us) override;
  hal::CanBusState state() const override;
  hal::CanBusStats stats() const override;

  int last_errno() const { return last_errno_.load(); }
  bool kernel_timestamps() const { return kernel_stamps_; }
  uint64_t filtered() const { return filtered_.load(); }
  uint64_t kernel_stamped() const { return kernel_stamped_.load(); }
  int fd() const { return fd_.get(); }

 private:
  hal::Status finish_setup(const SocketCanConfig& config);
  hal::Status fail_errno(int err, hal::Status s);

  UniqueFd fd_;
  SocketCanConfig config_;
  bool kernel_stamps_ = false;
  bool is_can_socket_ = false;
  std::atomic<int> last_errno_{0};
  std::atomic<uint64_t> filtered_{0};
  std::atomic<uint64_t> kernel_stamped_{0};
  mutable std::mutex mu_;  ///< guards state_, stats_, last stamps
  hal::CanBusState state_ = hal::CanBusState::kStopped;
  hal::CanBusStats stats_;
  uint32_t last_drop_count_ = 0;
  uint64_t last_stamp_us_ = 0;
};

}  // namespace poleslam::platform
