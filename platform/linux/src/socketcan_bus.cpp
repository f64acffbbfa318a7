#include "platform/socketcan_bus.hpp"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>

#include <cstring>
#include <utility>

namespace poleslam::platform {

using hal::CanFrame;
using hal::Status;

// hal::CanFrame uses the SocketCAN flag bits and error classes unchanged.
static_assert(CanFrame::kExtendedFlag == CAN_EFF_FLAG, "EFF flag");
static_assert(CanFrame::kRtrFlag == CAN_RTR_FLAG, "RTR flag");
static_assert(CanFrame::kErrorFlag == CAN_ERR_FLAG, "ERR flag");
static_assert(CanFrame::kIdMask == CAN_EFF_MASK, "id mask");
static_assert(hal::can_err::kBusOff == CAN_ERR_BUSOFF, "bus-off class");
static_assert(hal::can_err::kController == CAN_ERR_CRTL, "controller class");
static_assert(hal::can_err::kRestarted == CAN_ERR_RESTARTED, "restarted class");
static_assert(hal::can_err::kCrtlRxPassive == CAN_ERR_CRTL_RX_PASSIVE, "passive");
static_assert(hal::can_err::kCrtlActive == CAN_ERR_CRTL_ACTIVE, "active");
static_assert(sizeof(struct can_frame) == 16, "classic CAN frame is 16 bytes on the wire");

namespace {

uint64_t mono_now_us() {
  timespec ts{};
  if (::clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0;
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

int64_t real_now_us() {
  timespec ts{};
  if (::clock_gettime(CLOCK_REALTIME, &ts) != 0) return 0;
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + static_cast<int64_t>(ts.tv_nsec) / 1000;
}

// Waits for `events` on fd until the monotonic deadline. @return 1 ready, 0 timeout, -1 error
// (errno set). EINTR restarts with the remaining time.
int wait_fd(int fd, short events, uint64_t deadline_us, short* revents) {
  for (;;) {
    const uint64_t now = mono_now_us();
    const uint64_t left = deadline_us > now ? deadline_us - now : 0;
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(left / 1000000u);
    ts.tv_nsec = static_cast<long>((left % 1000000u) * 1000u);
    pollfd p{};
    p.fd = fd;
    p.events = events;
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    if (r == 0) return 0;
    *revents = p.revents;
    return 1;
  }
}

}  // namespace

bool can_filters_pass(const std::vector<CanIdFilter>& filters, uint32_t id) {
  if (filters.empty()) return true;
  for (const CanIdFilter& f : filters) {
    const bool match = ((id ^ f.id) & f.mask) == 0;
    if (match != f.invert) return true;
  }
  return false;
}

Status SocketCanBus::fail_errno(int err, Status s) {
  last_errno_.store(err);
  return s;
}

void SocketCanBus::close() {
  fd_.reset();
  std::lock_guard<std::mutex> lock(mu_);
  state_ = hal::CanBusState::kStopped;
}

Status SocketCanBus::open(const SocketCanConfig& config) {
  close();
  if (config.interface.empty() || config.interface.size() >= IFNAMSIZ)
    return Status::kInvalidArgument;
  UniqueFd fd(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
  if (!fd.valid()) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT || e == ENOSYS)
      return fail_errno(e, Status::kUnsupported);
    return fail_errno(e, Status::kIoError);
  }
  const unsigned ifindex = ::if_nametoindex(config.interface.c_str());
  if (ifindex == 0) return fail_errno(errno, Status::kInvalidArgument);

  if (!config.filters.empty()) {
    std::vector<can_filter> kf;
    kf.reserve(config.filters.size());
    for (const CanIdFilter& f : config.filters) {
      can_filter k{};
      k.can_id = f.id | (f.invert ? CAN_INV_FILTER : 0u);
      k.can_mask = f.mask;
      kf.push_back(k);
    }
    if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FILTER, kf.data(),
                     static_cast<socklen_t>(kf.size() * sizeof(can_filter))) != 0)
      return fail_errno(errno, Status::kIoError);
  }
  const can_err_mask_t err_mask = config.error_mask & CAN_ERR_MASK;
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) != 0)
    return fail_errno(errno, Status::kIoError);
  const int one = 1;
  // Dropped-frame counter of the socket queue (ancillary SO_RXQ_OVFL on every read).
  if (::setsockopt(fd.get(), SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one)) != 0)
    return fail_errno(errno, Status::kIoError);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(ifindex);
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
    return fail_errno(errno, Status::kIoError);
  fd_ = std::move(fd);
  is_can_socket_ = true;
  return finish_setup(config);
}

Status SocketCanBus::adopt(UniqueFd fd, const SocketCanConfig& config) {
  close();
  if (!fd.valid()) return Status::kInvalidArgument;
  int type = 0;
  socklen_t len = sizeof(type);
  if (::getsockopt(fd.get(), SOL_SOCKET, SO_TYPE, &type, &len) != 0)
    return fail_errno(errno, Status::kInvalidArgument);  // not a socket
  if (type != SOCK_SEQPACKET && type != SOCK_DGRAM && type != SOCK_RAW)
    return fail_errno(EPROTOTYPE, Status::kInvalidArgument);  // byte streams lose framing
  const int flags = ::fcntl(fd.get(), F_GETFL);
  if (flags < 0) return fail_errno(errno, Status::kIoError);
  if (::fcntl(fd.get(), F_SETFL, flags | O_NONBLOCK) != 0)
    return fail_errno(errno, Status::kIoError);
  fd_ = std::move(fd);
  is_can_socket_ = false;
  return finish_setup(config);
}

Status SocketCanBus::finish_setup(const SocketCanConfig& config) {
  config_ = config;
  kernel_stamps_ = false;
  if (config.receive_buffer_bytes > 0) {
    if (::setsockopt(fd_.get(), SOL_SOCKET, SO_RCVBUF, &config.receive_buffer_bytes, sizeof(int)) !=
        0) {
      const int e = errno;
      fd_.reset();
      return fail_errno(e, Status::kIoError);
    }
  }
  if (config.kernel_timestamps) {
    const int one = 1;
    if (::setsockopt(fd_.get(), SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one)) == 0) {
      kernel_stamps_ = true;
    } else if (is_can_socket_) {
      const int e = errno;
      fd_.reset();
      return fail_errno(e, Status::kIoError);
    }
    // A substitute socket without SO_TIMESTAMP support is stamped at read time instead.
  }
  std::lock_guard<std::mutex> lock(mu_);
  state_ = hal::CanBusState::kErrorActive;
  last_drop_count_ = 0;
  last_stamp_us_ = 0;
  return Status::kOk;
}

hal::CanBusState SocketCanBus::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return state_;
}

hal::CanBusStats SocketCanBus::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

Status SocketCanBus::send(const CanFrame& frame, uint32_t timeout_us) {
  if (!fd_.valid()) return Status::kNotReady;
  if (frame.dlc > 8) return Status::kInvalidArgument;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (state_ == hal::CanBusState::kBusOff) {
      ++stats_.tx_errors;
      return Status::kBusOff;
    }
  }
  struct can_frame cf;
  std::memset(&cf, 0, sizeof(cf));
  cf.can_id = frame.id;
  cf.can_dlc = frame.dlc;
  std::memcpy(cf.data, frame.data, frame.dlc);
  const uint64_t deadline = mono_now_us() + timeout_us;
  auto tx_fail = [this](int e, Status s) {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.tx_errors;
    last_errno_.store(e);
    return s;
  };
  for (;;) {
    const ssize_t n = ::send(fd_.get(), &cf, sizeof(cf), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(sizeof(cf))) {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.tx_frames;
      return Status::kOk;
    }
    if (n >= 0) return tx_fail(EMSGSIZE, Status::kIoError);  // short datagram: never partial
    const int e = errno;
    if (e == EINTR) continue;
    if (e == EAGAIN || e == EWOULDBLOCK || e == ENOBUFS) {
      // ENOBUFS: the CAN device queue is full; poll() does not signal its draining, so wait in
      // short steps until the deadline.
      const uint64_t now = mono_now_us();
      if (now >= deadline) return tx_fail(e, Status::kTimeout);
      const uint64_t step =
          e == ENOBUFS ? (deadline - now < 1000 ? deadline - now : 1000) : deadline - now;
      short rev = 0;
      const int r = wait_fd(fd_.get(), POLLOUT, now + step, &rev);
      if (r < 0) return tx_fail(errno, Status::kIoError);
      continue;
    }
    if (e == EPIPE || e == ECONNRESET || e == ENOTCONN) return tx_fail(e, Status::kDisconnected);
    if (e == ENETDOWN) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        state_ = hal::CanBusState::kStopped;
      }
      return tx_fail(e, Status::kIoError);
    }
    return tx_fail(e, Status::kIoError);
  }
}

Status SocketCanBus::receive(CanFrame* out, uint32_t timeout_us) {
  if (out == nullptr) return Status::kInvalidArgument;
  if (!fd_.valid()) return Status::kNotReady;
  const uint64_t deadline = mono_now_us() + timeout_us;
  for (;;) {
    struct can_frame cf;
    std::memset(&cf, 0, sizeof(cf));
    iovec iov{};
    iov.iov_base = &cf;
    iov.iov_len = sizeof(cf);
    alignas(
        cmsghdr) unsigned char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_.get(), &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int e = errno;
      if (e == EINTR) continue;
      if (e == EAGAIN || e == EWOULDBLOCK) {
        short rev = 0;
        if (mono_now_us() >= deadline) return Status::kTimeout;
        const int r = wait_fd(fd_.get(), POLLIN, deadline, &rev);
        if (r < 0) return fail_errno(errno, Status::kIoError);
        if (r == 0) return Status::kTimeout;
        if ((rev & POLLNVAL) != 0) return fail_errno(EBADF, Status::kIoError);
        continue;  // POLLIN, POLLHUP or POLLERR: recvmsg tells which
      }
      if (e == ECONNREFUSED) {
        // UDP: a previous datagram hit a closed port (ICMP). Not fatal for the receive side.
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.tx_errors;
        continue;
      }
      if (e == ENETDOWN || e == ECONNRESET || e == ENODEV) {
        {
          std::lock_guard<std::mutex> lock(mu_);
          state_ = hal::CanBusState::kStopped;
        }
        return fail_errno(e, Status::kDisconnected);
      }
      {
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.rx_errors;
      }
      return fail_errno(e, Status::kIoError);
    }
    if (n == 0) {
      // SOCK_SEQPACKET: orderly shutdown of the peer. (CAN_RAW never returns 0.)
      return fail_errno(0, Status::kDisconnected);
    }
    const uint64_t read_mono = mono_now_us();
    const int64_t read_real = real_now_us();
    std::lock_guard<std::mutex> lock(mu_);
    // Drop counter first: it is valid even for a frame we then discard.
    int64_t kernel_real_us = -1;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMP && c->cmsg_len >= CMSG_LEN(sizeof(timeval))) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
        kernel_real_us = static_cast<int64_t>(tv.tv_sec) * 1000000 + tv.tv_usec;
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
        uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        stats_.rx_overruns += static_cast<uint32_t>(drops - last_drop_count_);
        last_drop_count_ = drops;
      }
    }
    if ((msg.msg_flags & (MSG_TRUNC | MSG_CTRUNC)) != 0 || n != static_cast<ssize_t>(sizeof(cf)) ||
        cf.can_dlc > 8) {
      ++stats_.rx_errors;  // not one classic frame: drop it, keep waiting
      continue;
    }
    CanFrame f;
    f.id = cf.can_id;
    f.dlc = cf.can_dlc;
    std::memcpy(f.data, cf.data, cf.can_dlc);
    const bool is_err = (f.id & CanFrame::kErrorFlag) != 0;
    if (is_err ? (f.id & config_.error_mask & CAN_ERR_MASK) == 0
               : !can_filters_pass(config_.filters, f.id)) {
      filtered_.fetch_add(1);
      continue;
    }
    uint64_t stamp = read_mono;
    if (kernel_real_us >= 0) {
      kernel_stamped_.fetch_add(1);
      const int64_t age = read_real - kernel_real_us;  // time since the kernel stamped it
      if (age > 0)
        stamp = static_cast<uint64_t>(age) < read_mono ? read_mono - static_cast<uint64_t>(age) : 0;
    }
    if (stamp < last_stamp_us_) stamp = last_stamp_us_;  // never backwards
    last_stamp_us_ = stamp;
    f.stamp_us = stamp;
    ++stats_.rx_frames;
    if (is_err) {
      hal::apply_error_frame(f, &state_, &stats_);
    } else if (state_ == hal::CanBusState::kBusOff) {
      state_ = hal::CanBusState::kErrorActive;  // receiving proves the controller is back
    }
    *out = f;
    return Status::kOk;
  }
}

}  // namespace poleslam::platform
