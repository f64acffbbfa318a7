// platform/modbus/src/pose_server.cpp: poll()-driven Modbus TCP server over libmodbus.
#include "modbus_server/pose_server.hpp"

#include <arpa/inet.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>
#include <vector>

#include "platform/unique_fd.hpp"

namespace poleslam::platform::modbus {

namespace {

uint64_t monotonic_us() {
  timespec ts{};
  if (::clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0;
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

void set_error(std::string* error, const std::string& what) {
  if (error != nullptr) *error = what;
}

std::string errno_text(const char* call, int err) {
  return std::string(call) + ": " + std::strerror(err);
}

constexpr uint8_t kExServerBusy = 0x06;
constexpr int kMaxPollTimeoutMs = 200;
constexpr int kMaxRecvPerWake = 8;  // fairness: one chatty client cannot starve the others
constexpr int kMaxAcceptPerWake = 32;

}  // namespace

struct PoseServer::Impl {
  struct Client {
    UniqueFd fd;
    uint8_t buf[kMaxAduLength] = {};
    size_t len = 0;                 // buffered bytes of the request being assembled
    uint64_t request_start_us = 0;  // first byte of the buffered request
    uint64_t last_activity_us = 0;
  };

  ServerConfig cfg;
  UniqueFd listen_fd;
  UniqueFd wake_fd;
  modbus_t* ctx = nullptr;
  modbus_mapping_t* mapping = nullptr;
  std::vector<Client> clients;
  std::vector<pollfd> pfds;
  std::vector<int> pfd_client;  // pfds[i] -> client index, -1 for the wake / listen fds
  std::atomic<bool> stop_requested{false};
  uint16_t next_cmd_seq = 1;
  uint16_t last_cmd_seq = 0;
  PoseSnapshot last_snapshot;  // fallback when a seqlock read keeps tearing

  std::atomic<uint64_t> connections_accepted{0}, connections_rejected{0}, clients_connected{0},
      clients_closed{0}, dropped_bad_header{0}, dropped_mid_request{0}, dropped_timeout{0},
      dropped_io_error{0}, requests{0}, replies{0}, exceptions{0}, commands_queued{0},
      commands_rejected_busy{0}, poll_errors{0};

  static void bump(std::atomic<uint64_t>& c) { c.fetch_add(1, std::memory_order_relaxed); }

  void free_libmodbus() {
    if (ctx != nullptr) {
      modbus_set_socket(ctx, -1);  // the context never owns our sockets
      modbus_free(ctx);
      ctx = nullptr;
    }
    if (mapping != nullptr) {
      modbus_mapping_free(mapping);
      mapping = nullptr;
    }
  }

  // Counts before closing, so a peer that sees the close also sees the counter.
  void drop(Client& c, std::atomic<uint64_t>& reason) {
    bump(reason);
    clients_connected.fetch_sub(1, std::memory_order_relaxed);
    c.len = 0;
    c.fd.reset();
  }

  uint16_t dropped_total_u16() const {
    const uint64_t d = dropped_bad_header.load(std::memory_order_relaxed) +
                       dropped_mid_request.load(std::memory_order_relaxed) +
                       dropped_timeout.load(std::memory_order_relaxed) +
                       dropped_io_error.load(std::memory_order_relaxed);
    return static_cast<uint16_t>(d & 0xFFFFu);
  }
};

PoseServer::PoseServer() : impl_(new Impl) {}

PoseServer::~PoseServer() {
  stop();
}

hal::Status PoseServer::start(const ServerConfig& config, std::string* error) {
  if (thread_.joinable()) {
    set_error(error, "modbus server already running");
    return hal::Status::kNotReady;
  }
  if (config.max_clients < 1 || config.max_clients > 1000) {
    set_error(error, "max_clients must be in 1..1000");
    return hal::Status::kInvalidArgument;
  }
  if (config.request_timeout_ms < 1 || config.idle_timeout_ms < 0 || config.stale_after_ms < 1) {
    set_error(error, "request_timeout_ms and stale_after_ms must be >= 1, idle_timeout_ms >= 0");
    return hal::Status::kInvalidArgument;
  }
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(config.port);
  if (::inet_pton(AF_INET, config.bind_address.c_str(), &addr.sin_addr) != 1) {
    set_error(error, "bad IPv4 bind address '" + config.bind_address + "'");
    return hal::Status::kInvalidArgument;
  }

  Impl& im = *impl_;
  im.cfg = config;
  im.stop_requested.store(false);

  UniqueFd lfd(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!lfd.valid()) {
    set_error(error, errno_text("socket", errno));
    return hal::Status::kIoError;
  }
  const int one = 1;
  if (::setsockopt(lfd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) != 0) {
    set_error(error, errno_text("setsockopt(SO_REUSEADDR)", errno));
    return hal::Status::kIoError;
  }
  if (::bind(lfd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    set_error(error, errno_text("bind", errno) + " (" + config.bind_address + ":" +
                         std::to_string(config.port) + ")");
    return hal::Status::kIoError;
  }
  if (::listen(lfd.get(), 128) != 0) {
    set_error(error, errno_text("listen", errno));
    return hal::Status::kIoError;
  }
  sockaddr_in bound{};
  socklen_t bound_len = sizeof(bound);
  if (::getsockname(lfd.get(), reinterpret_cast<sockaddr*>(&bound), &bound_len) != 0) {
    set_error(error, errno_text("getsockname", errno));
    return hal::Status::kIoError;
  }
  UniqueFd wfd(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!wfd.valid()) {
    set_error(error, errno_text("eventfd", errno));
    return hal::Status::kIoError;
  }

  // The context is only a reply formatter here: it never connects, listens or closes.
  im.ctx = modbus_new_tcp(config.bind_address.c_str(), config.port);
  im.mapping = modbus_mapping_new(0, 0, hr::kCount, ir::kCount);
  if (im.ctx == nullptr || im.mapping == nullptr) {
    set_error(error, std::string("libmodbus: ") + modbus_strerror(errno));
    im.free_libmodbus();
    return hal::Status::kIoError;
  }

  im.clients = std::vector<Impl::Client>(static_cast<size_t>(config.max_clients));
  im.pfds.assign(static_cast<size_t>(config.max_clients) + 2, pollfd{});
  im.pfd_client.assign(im.pfds.size(), -1);
  im.listen_fd = std::move(lfd);
  im.wake_fd = std::move(wfd);
  im.next_cmd_seq = 1;
  im.last_cmd_seq = 0;
  for (auto* c :
       {&im.connections_accepted, &im.connections_rejected, &im.clients_connected,
        &im.clients_closed, &im.dropped_bad_header, &im.dropped_mid_request, &im.dropped_timeout,
        &im.dropped_io_error, &im.requests, &im.replies, &im.exceptions, &im.commands_queued,
        &im.commands_rejected_busy, &im.poll_errors}) {
    c->store(0, std::memory_order_relaxed);
  }

  bound_port_.store(ntohs(bound.sin_port), std::memory_order_release);
  running_.store(true, std::memory_order_release);
  try {
    thread_ = std::thread([this] { run(); });
  } catch (const std::system_error& e) {
    running_.store(false, std::memory_order_release);
    bound_port_.store(0, std::memory_order_release);
    im.listen_fd.reset();
    im.wake_fd.reset();
    im.free_libmodbus();
    set_error(error, std::string("cannot start server thread: ") + e.what());
    return hal::Status::kIoError;
  }
  return hal::Status::kOk;
}

void PoseServer::stop() {
  if (!thread_.joinable()) return;
  Impl& im = *impl_;
  im.stop_requested.store(true, std::memory_order_release);
  const uint64_t one = 1;
  for (;;) {
    const ssize_t n = ::write(im.wake_fd.get(), &one, sizeof(one));
    // EAGAIN means the counter is already non-zero: the thread will wake anyway.
    if (n == static_cast<ssize_t>(sizeof(one)) || (n < 0 && errno != EINTR)) break;
  }
  thread_.join();
  for (auto& c : im.clients) c.fd.reset();
  im.clients_connected.store(0, std::memory_order_relaxed);
  im.listen_fd.reset();
  im.wake_fd.reset();
  im.free_libmodbus();
  bound_port_.store(0, std::memory_order_release);
  running_.store(false, std::memory_order_release);
}

void PoseServer::publish(const PoseSnapshot& snapshot) {
  snapshot_.write(snapshot);
  last_publish_us_.store(monotonic_us(), std::memory_order_release);
}

ServerStats PoseServer::stats() const {
  const Impl& im = *impl_;
  ServerStats s;
  s.connections_accepted = im.connections_accepted.load(std::memory_order_relaxed);
  s.connections_rejected = im.connections_rejected.load(std::memory_order_relaxed);
  s.clients_connected = im.clients_connected.load(std::memory_order_relaxed);
  s.clients_closed = im.clients_closed.load(std::memory_order_relaxed);
  s.dropped_bad_header = im.dropped_bad_header.load(std::memory_order_relaxed);
  s.dropped_mid_request = im.dropped_mid_request.load(std::memory_order_relaxed);
  s.dropped_timeout = im.dropped_timeout.load(std::memory_order_relaxed);
  s.dropped_io_error = im.dropped_io_error.load(std::memory_order_relaxed);
  s.requests = im.requests.load(std::memory_order_relaxed);
  s.replies = im.replies.load(std::memory_order_relaxed);
  s.exceptions = im.exceptions.load(std::memory_order_relaxed);
  s.commands_queued = im.commands_queued.load(std::memory_order_relaxed);
  s.commands_rejected_busy = im.commands_rejected_busy.load(std::memory_order_relaxed);
  s.publishes = snapshot_.writes();
  s.poll_errors = im.poll_errors.load(std::memory_order_relaxed);
  return s;
}

void PoseServer::run() {
  Impl& im = *impl_;
  const ServerConfig& cfg = im.cfg;
  const uint64_t request_timeout_us = static_cast<uint64_t>(cfg.request_timeout_ms) * 1000u;
  const uint64_t idle_timeout_us = static_cast<uint64_t>(cfg.idle_timeout_ms) * 1000u;

  auto refresh_input_registers = [&](uint64_t now) {
    PoseSnapshot snap;
    if (snapshot_.read(&snap)) im.last_snapshot = snap;
    ServerFields f;
    const uint64_t writes = snapshot_.writes();
    f.heartbeat = static_cast<uint16_t>(writes & 0xFFFFu);
    f.never_published = writes == 0;
    const uint64_t last = last_publish_us_.load(std::memory_order_acquire);
    const uint64_t age_us = (writes == 0 || now < last) ? 0 : now - last;
    f.age_ms = age_us / 1000u > 0xFFFFu ? 0xFFFFu : static_cast<uint16_t>(age_us / 1000u);
    f.stale = writes == 0 || age_us > static_cast<uint64_t>(cfg.stale_after_ms) * 1000u;
    f.clients = static_cast<uint16_t>(im.clients_connected.load(std::memory_order_relaxed));
    f.cmd_accepted_seq = im.last_cmd_seq;
    f.clients_dropped = im.dropped_total_u16();
    f.exceptions = static_cast<uint16_t>(im.exceptions.load(std::memory_order_relaxed) & 0xFFFFu);
    encode_input_registers(im.last_snapshot, f, cfg.word_order, im.mapping->tab_input_registers);
  };

  // @return false when the client was dropped (its socket is closed).
  auto handle_request = [&](Impl::Client& c, const uint8_t* adu, size_t len, uint64_t now) {
    Impl::bump(im.requests);
    RequestCheck check = check_request(adu, len);
    const bool queue_command = check.exception == 0 && check.writes_command &&
                               check.command_value != static_cast<uint16_t>(CommandCode::kNone);
    if (queue_command && commands_.full()) {
      check.exception = kExServerBusy;
      Impl::bump(im.commands_rejected_busy);
    }
    if (check.exception == 0 && queue_command) {
      // Queue before replying, so a client that has its reply knows the command is queued.
      // Arguments: the holding registers as they will be after this write.
      uint16_t regs[hr::kCount];
      std::memcpy(regs, im.mapping->tab_registers, sizeof(regs));
      apply_write(check, adu, regs);
      Command cmd;
      cmd.seq = im.next_cmd_seq;
      cmd.code = static_cast<CommandCode>(check.command_value);
      cmd.reset_x_m = unpack_f32(regs + hr::kResetXF32, cfg.word_order);
      cmd.reset_y_m = unpack_f32(regs + hr::kResetYF32, cfg.word_order);
      cmd.reset_theta_rad = unpack_f32(regs + hr::kResetThetaF32, cfg.word_order);
      cmd.received_us = now;
      if (commands_.push(cmd)) {  // cannot fail: checked above, this thread is the producer
        im.last_cmd_seq = cmd.seq;
        im.next_cmd_seq = static_cast<uint16_t>(cmd.seq == 0xFFFFu ? 1 : cmd.seq + 1);
        Impl::bump(im.commands_queued);
      }
    }
    modbus_set_socket(im.ctx, c.fd.get());
    int rc = 0;
    if (check.exception != 0) {
      Impl::bump(im.exceptions);
      rc = modbus_reply_exception(im.ctx, adu, check.exception);
    } else {
      if (check.function == 0x04) refresh_input_registers(now);
      Impl::bump(im.replies);
      rc = modbus_reply(im.ctx, adu, static_cast<int>(len), im.mapping);
    }
    modbus_set_socket(im.ctx, -1);
    if (rc < 0) {  // send failed, or would have blocked (non-blocking socket, full send buffer)
      im.drop(c, im.dropped_io_error);
      return false;
    }
    return true;
  };

  auto service_client = [&](Impl::Client& c) {
    for (int round = 0; round < kMaxRecvPerWake; ++round) {
      const size_t space = sizeof(c.buf) - c.len;
      if (space == 0) {  // cannot happen (a frame fits the buffer); never recv() 0 bytes as EOF
        im.drop(c, im.dropped_bad_header);
        return;
      }
      const ssize_t n = ::recv(c.fd.get(), c.buf + c.len, space, MSG_DONTWAIT);
      const uint64_t now = monotonic_us();
      if (n == 0) {
        im.drop(c, c.len > 0 ? im.dropped_mid_request : im.clients_closed);
        return;
      }
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) return;
        if (c.len > 0) {
          im.drop(c, im.dropped_mid_request);
        } else {
          im.drop(c, errno == ECONNRESET ? im.clients_closed : im.dropped_io_error);
        }
        return;
      }
      if (c.len == 0) c.request_start_us = now;
      c.len += static_cast<size_t>(n);
      c.last_activity_us = now;
      for (;;) {
        size_t frame = 0;
        const FrameStatus fs = frame_length(c.buf, c.len, &frame);
        if (fs == FrameStatus::kBadHeader) {
          im.drop(c, im.dropped_bad_header);
          return;
        }
        if (fs == FrameStatus::kNeedMore) break;
        if (!handle_request(c, c.buf, frame, now)) return;
        c.len -= frame;
        if (c.len > 0) {
          std::memmove(c.buf, c.buf + frame, c.len);
          c.request_start_us = now;  // the pipelined rest starts its own request clock
        }
      }
    }
  };

  auto accept_clients = [&]() {
    for (int i = 0; i < kMaxAcceptPerWake; ++i) {
      const int fd = ::accept4(im.listen_fd.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EINTR || errno == ECONNABORTED || errno == EPROTO) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK) Impl::bump(im.poll_errors);
        return;
      }
      UniqueFd owned(fd);
      Impl::Client* slot = nullptr;
      for (auto& c : im.clients) {
        if (!c.fd.valid()) {
          slot = &c;
          break;
        }
      }
      if (slot == nullptr) {
        Impl::bump(im.connections_rejected);
        owned.reset();
        continue;
      }
      const int one = 1;
      if (::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one)) != 0) {
        Impl::bump(im.poll_errors);
        continue;
      }
      const uint64_t now = monotonic_us();
      slot->fd = std::move(owned);
      slot->len = 0;
      slot->request_start_us = now;
      slot->last_activity_us = now;
      Impl::bump(im.connections_accepted);
      Impl::bump(im.clients_connected);
    }
  };

  while (!im.stop_requested.load(std::memory_order_acquire)) {
    // Deadlines: the nearest request or idle timeout decides how long poll() may sleep.
    const uint64_t now = monotonic_us();
    uint64_t next_deadline = now + static_cast<uint64_t>(kMaxPollTimeoutMs) * 1000u;
    size_t n = 0;
    im.pfds[n] = pollfd{im.wake_fd.get(), POLLIN, 0};
    im.pfd_client[n++] = -1;
    im.pfds[n] = pollfd{im.listen_fd.get(), POLLIN, 0};
    im.pfd_client[n++] = -1;
    for (size_t i = 0; i < im.clients.size(); ++i) {
      Impl::Client& c = im.clients[i];
      if (!c.fd.valid()) continue;
      if (c.len > 0 && now - c.request_start_us >= request_timeout_us) {
        im.drop(c, im.dropped_timeout);
        continue;
      }
      if (idle_timeout_us > 0 && now - c.last_activity_us >= idle_timeout_us) {
        im.drop(c, im.dropped_timeout);
        continue;
      }
      if (c.len > 0 && c.request_start_us + request_timeout_us < next_deadline) {
        next_deadline = c.request_start_us + request_timeout_us;
      }
      if (idle_timeout_us > 0 && c.last_activity_us + idle_timeout_us < next_deadline) {
        next_deadline = c.last_activity_us + idle_timeout_us;
      }
      im.pfds[n] = pollfd{c.fd.get(), POLLIN, 0};
      im.pfd_client[n++] = static_cast<int>(i);
    }
    const int timeout_ms =
        next_deadline > now ? static_cast<int>((next_deadline - now + 999u) / 1000u) : 0;
    const int rc = ::poll(im.pfds.data(), static_cast<nfds_t>(n), timeout_ms);
    if (rc < 0) {
      if (errno == EINTR) continue;
      Impl::bump(im.poll_errors);
      ::usleep(10000);  // EINVAL/ENOMEM: back off rather than spin
      continue;
    }
    if (rc == 0) continue;
    if (im.pfds[0].revents != 0) {
      uint64_t value = 0;
      const ssize_t r = ::read(im.wake_fd.get(), &value, sizeof(value));
      (void)r;  // EAGAIN (already drained) is fine: stop_requested is the real signal
      if (im.stop_requested.load(std::memory_order_acquire)) break;
    }
    for (size_t k = 2; k < n; ++k) {
      if (im.pfds[k].revents == 0) continue;
      Impl::Client& c = im.clients[static_cast<size_t>(im.pfd_client[k])];
      if (!c.fd.valid()) continue;
      if (im.pfds[k].revents & POLLNVAL) {
        im.drop(c, im.dropped_io_error);
        continue;
      }
      // POLLHUP/POLLERR are handled by recv(): it reports EOF or the pending socket error.
      service_client(c);
    }
    // Accept after serving so a slot freed this round can be reused at once.
    if (im.pfds[1].revents & POLLIN) accept_clients();
  }
  for (auto& c : im.clients) {
    if (c.fd.valid()) c.fd.reset();
  }
}

}  // namespace poleslam::platform::modbus
