// modbus_server/pose_server.hpp: the Modbus TCP pose server (register map: register_map.hpp,
// docs/modbus.md).
//
// Threading:
//   - start() binds the listening socket on the caller's thread (so a bad port is reported there)
//     and starts one server thread. stop() (or the destructor) wakes it and joins it.
//   - The server thread alone owns every socket, the libmodbus context and the register mapping
//     (libmodbus contexts are not thread-safe; modbus_set_socket() points the one context at the
//     client being answered).
//   - publish() is called by the estimator thread (one publisher at a time). It is wait-free and
//     allocation-free: it writes a seqlock and two atomics, never takes a lock and never waits
//     for the server thread. A reply reads the latest complete snapshot.
//   - poll_command() is called by the estimator thread (one consumer at a time); wait-free.
//   - stats(), port(), running() may be called from any thread.
//
// Serving: poll() over the listening socket, a wake-up eventfd and every client. Bytes from each
// client are framed by the MBAP length in a per-client buffer (non-blocking recv), so a client
// that sends half a request never stalls the others (libmodbus' modbus_receive() would block on
// it). Each complete request is checked against the map (check_request) and answered with
// modbus_reply() or modbus_reply_exception(). A bad MBAP header, a peer that closes with a
// partial request buffered, a request not completed within request_timeout_ms, a client that
// stays silent for idle_timeout_ms, and a client whose replies cannot be sent without blocking
// are dropped and counted. Connections beyond max_clients are accepted and closed at once.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "hal/status.hpp"
#include "modbus_server/handoff.hpp"
#include "modbus_server/register_map.hpp"

namespace poleslam::platform::modbus {

struct ServerConfig {
  std::string bind_address = "0.0.0.0";  ///< IPv4 dotted quad; "127.0.0.1" for local only
  uint16_t port = 1502;                  ///< 0 picks a free port (see PoseServer::port())
  WordOrder word_order = WordOrder::kABCD;
  int max_clients = 64;           ///< simultaneous connections; 1..1000
  int request_timeout_ms = 1000;  ///< a started request must complete within this
  int idle_timeout_ms = 60000;    ///< drop a silent client after this; 0 = never
  int stale_after_ms = 500;       ///< status_bits::kStale when no publish for this long
};

/// A command written to the holding registers, queued for the estimator loop.
struct Command {
  uint16_t seq = 0;  ///< 1, 2, ... (wraps, skipping 0); echoed in ir::kCmdAcceptedSeq
  CommandCode code = CommandCode::kNone;
  float reset_x_m = 0.0f;  ///< kResetAtPose arguments (hr::kResetXF32...) at write time
  float reset_y_m = 0.0f;
  float reset_theta_rad = 0.0f;
  uint64_t received_us = 0;  ///< CLOCK_MONOTONIC
};

/// Counters since start(). Snapshot copy; fields are monotonic.
struct ServerStats {
  uint64_t connections_accepted = 0;
  uint64_t connections_rejected = 0;  ///< over max_clients
  uint64_t clients_connected = 0;     ///< now
  uint64_t clients_closed = 0;        ///< peer closed cleanly between requests
  uint64_t dropped_bad_header = 0;    ///< MBAP protocol id / length invalid
  uint64_t dropped_mid_request = 0;   ///< peer closed or reset with a partial request buffered
  uint64_t dropped_timeout = 0;       ///< request_timeout_ms or idle_timeout_ms expired
  uint64_t dropped_io_error = 0;      ///< recv/send failed, or a reply would have blocked
  uint64_t requests = 0;              ///< complete requests received
  uint64_t replies = 0;               ///< normal replies sent
  uint64_t exceptions = 0;            ///< exception replies sent
  uint64_t commands_queued = 0;
  uint64_t commands_rejected_busy = 0;  ///< command queue full (exception 6)
  uint64_t publishes = 0;
  uint64_t poll_errors = 0;  ///< poll()/accept() failures other than EINTR/EAGAIN
};

class PoseServer {
 public:
  PoseServer();
  ~PoseServer();  ///< stops the server if running
  PoseServer(const PoseServer&) = delete;
  PoseServer& operator=(const PoseServer&) = delete;

  /// Validates `config`, binds and listens, allocates all per-client storage, starts the
  /// thread. @return kOk; kInvalidArgument (bad address, max_clients, timeouts); kIoError
  /// (socket/bind/listen failed, e.g. port in use; *error says which call and why);
  /// kNotReady when already running.
  hal::Status start(const ServerConfig& config, std::string* error = nullptr);
  /// Wakes and joins the server thread and closes every socket. Idempotent.
  void stop();
  bool running() const { return running_.load(std::memory_order_acquire); }
  /// The bound port (useful with config.port = 0). 0 before start().
  uint16_t port() const { return bound_port_.load(std::memory_order_acquire); }

  /// Estimator thread. Wait-free, allocation-free; safe before start() and after stop().
  void publish(const PoseSnapshot& snapshot);
  /// Estimator thread. @return true and the oldest queued command, false when none.
  bool poll_command(Command* out) { return commands_.pop(out); }

  ServerStats stats() const;

  static constexpr size_t kCommandQueueCapacity = 16;

 private:
  struct Impl;
  void run();

  std::unique_ptr<Impl> impl_;  // server-thread state (sockets, libmodbus context, mapping)
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<uint16_t> bound_port_{0};

  // Estimator -> server hand-off.
  SeqLock<PoseSnapshot> snapshot_;
  std::atomic<uint64_t> publish_count_{0};
  std::atomic<uint64_t> last_publish_us_{0};
  // Server -> estimator hand-off.
  SpscQueue<Command, kCommandQueueCapacity> commands_;
};

}  // namespace poleslam::platform::modbus
