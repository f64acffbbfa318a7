// can_encoder/can_wheel_encoder.hpp: hal::WheelEncoder over an injected hal::CanBus.
//
// Receives frames from the bus and feeds them to an EncoderDecoder; optionally acts as the
// CANopen SYNC producer (the host is usually the network master on the robot). Owns nothing
// but the decoder: the bus and the clock are borrowed and must outlive this object.
// Threading: poll() from one thread; stats()/decoder() from that same thread.
#pragma once

#include <cstdint>

#include "can_encoder/encoder_decoder.hpp"
#include "hal/can_bus.hpp"
#include "hal/clock.hpp"
#include "hal/wheel_encoder.hpp"

namespace poleslam::drivers::can_encoder {

struct AdapterConfig {
  Config decoder;
  /// > 0: poll() sends a SYNC (with counter when decoder.sync_has_counter) every this many
  /// microseconds of `clock` and feeds it to the decoder itself (SocketCAN does not loop a
  /// socket's own frames back to it). 0: another node produces SYNC.
  uint32_t produce_sync_period_us = 0;
  uint32_t send_timeout_us = 2000;
};

class CanWheelEncoder final : public hal::WheelEncoder {
 public:
  CanWheelEncoder(hal::CanBus& bus, const hal::Clock& clock, const AdapterConfig& config);

  /// @return kOk or kInvalidArgument (with *why) when the configuration is unusable.
  hal::Status init(const char** why);

  /// Waits at most timeout_us for the next increment.
  /// @return kOk with *out; kTimeout; kStale as soon as a wheel becomes stale / its drive dead,
  ///         and at the deadline while that lasts (never an invented increment); kBusOff
  ///         (also when an error frame leaves the bus in CanBusState::kBusOff),
  ///         kDisconnected or kIoError from the bus; kNotReady before a successful init().
  hal::Status poll(hal::WheelIncrement* out, uint32_t timeout_us) override;

  const EncoderStats& stats() const { return decoder_.stats(); }
  const EncoderDecoder& decoder() const { return decoder_; }
  uint64_t sync_sent() const { return sync_sent_; }
  uint64_t sync_send_failures() const { return sync_send_failures_; }

 private:
  hal::Status maybe_send_sync(uint64_t now_us, hal::WheelIncrement* out);
  uint64_t stale_events() const;

  hal::CanBus& bus_;
  const hal::Clock& clock_;
  AdapterConfig config_;
  EncoderDecoder decoder_;
  bool ready_ = false;
  uint64_t next_sync_us_ = 0;
  uint8_t sync_counter_ = 0;
  uint64_t sync_sent_ = 0;
  uint64_t sync_send_failures_ = 0;
};

}  // namespace poleslam::drivers::can_encoder
