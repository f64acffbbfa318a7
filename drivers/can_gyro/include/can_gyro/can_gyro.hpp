// can_gyro/can_gyro.hpp: two ways to get a GyroDecoder its frames.
//
// - CanYawRateSensor: hal::YawRateSensor over an injected hal::CanBus, when the gyro has a bus
//   (or a socket) of its own.
// - GyroTapBus: a hal::CanBus that sits between the bus and another consumer (CanWheelEncoder)
//   and shows every frame that consumer receives to a GyroDecoder, so that one socket serves
//   both. The daemon polls the encoder as before and drains the gyro samples after each poll.
//
// Both borrow what they are given (bus, clock, decoder), which must outlive them.
#pragma once

#include <cstdint>

#include "can_gyro/gyro_decoder.hpp"
#include "hal/can_bus.hpp"
#include "hal/clock.hpp"
#include "hal/yaw_rate_sensor.hpp"

namespace poleslam::drivers::can_gyro {

/// Threading: poll() from one thread; stats()/decoder() from that same thread.
class CanYawRateSensor final : public hal::YawRateSensor {
 public:
  CanYawRateSensor(hal::CanBus& bus, const hal::Clock& clock, const Config& config);

  /// @return kOk or kInvalidArgument (with *why) when the configuration is unusable.
  hal::Status init(const char** why);

  /// Waits at most timeout_us for the next reading.
  /// @return kOk with *out; kTimeout; kStale once the sensor became stale / its node dead
  ///         (noticed at the next frame of the bus or at the deadline), and at the deadline
  ///         while that lasts (never an invented reading); kBusOff
  ///         (also when an error frame leaves the bus in CanBusState::kBusOff),
  ///         kDisconnected or kIoError from the bus; kNotReady before a successful init().
  hal::Status poll(hal::YawRateSample* out, uint32_t timeout_us) override;

  const GyroStats& stats() const { return decoder_.stats(); }
  const GyroDecoder& decoder() const { return decoder_; }

 private:
  uint64_t unhealthy_events() const;

  hal::CanBus& bus_;
  const hal::Clock& clock_;
  GyroDecoder decoder_;
  bool ready_ = false;
};

/// Passes every call through to `inner`; each frame received through it is also fed to
/// `decoder`, and the samples it yields are queued for pop(). Frames are handed on unchanged
/// (the other consumer counts the gyro's frames as ignored, and the decoder counts its frames
/// as ignored). The decoder stays the caller's: call its check(now) on receive timeouts and read
/// its stats() from the receiving thread.
/// Threading: as hal::CanBus, send() may run on another thread; receive(), pop() and the decoder
/// belong to the receiving thread.
class GyroTapBus final : public hal::CanBus {
 public:
  /// Samples held between two drains: 256 cover 2.56 s of a 100 Hz gyro. A consumer's one
  /// receive-until-empty pass (the encoder adapter after a stalled loop turn reads every frame the
  /// socket holds before the daemon drains) may pass many gyro frames at once. 4 KiB.
  static constexpr uint32_t kQueueCapacity = 256;

  GyroTapBus(hal::CanBus& inner, GyroDecoder& decoder) : inner_(inner), decoder_(decoder) {}

  hal::Status send(const hal::CanFrame& frame, uint32_t timeout_us) override {
    return inner_.send(frame, timeout_us);
  }
  /// inner.receive(); a received frame is shown to the decoder before it is returned.
  hal::Status receive(hal::CanFrame* out, uint32_t timeout_us) override;
  hal::CanBusState state() const override { return inner_.state(); }
  hal::CanBusStats stats() const override { return inner_.stats(); }

  /// The oldest queued sample. @return kOk with *out, kWouldBlock when none is queued.
  hal::Status pop(hal::YawRateSample* out);
  uint32_t queued() const { return count_; }
  /// Samples lost because the queue was full when a new one came (the oldest one is dropped:
  /// the newest reading is the one that matters to a rate consumer).
  uint64_t overflows() const { return overflows_; }

 private:
  hal::CanBus& inner_;
  GyroDecoder& decoder_;
  hal::YawRateSample queue_[kQueueCapacity] = {};
  uint32_t head_ = 0;  ///< index of the oldest sample
  uint32_t count_ = 0;
  uint64_t overflows_ = 0;
};

}  // namespace poleslam::drivers::can_gyro
