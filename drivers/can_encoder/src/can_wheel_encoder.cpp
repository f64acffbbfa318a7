#include "can_encoder/can_wheel_encoder.hpp"

namespace poleslam::drivers::can_encoder {

using hal::CanFrame;
using hal::Status;

CanWheelEncoder::CanWheelEncoder(hal::CanBus& bus, const hal::Clock& clock,
                                 const AdapterConfig& config)
    : bus_(bus), clock_(clock), config_(config), decoder_(config.decoder) {}

Status CanWheelEncoder::init(const char** why) {
  const Status s = EncoderDecoder::validate(config_.decoder, why);
  if (s != Status::kOk) return s;
  if (config_.produce_sync_period_us > 0 && config_.decoder.pairing != Pairing::kSync) {
    if (why != nullptr) *why = "produce_sync_period_us needs Pairing::kSync";
    return Status::kInvalidArgument;
  }
  ready_ = true;
  next_sync_us_ = clock_.now_us();
  return Status::kOk;
}

uint64_t CanWheelEncoder::stale_events() const {
  const EncoderStats& s = decoder_.stats();
  return s.wheel[0].stale_events + s.wheel[1].stale_events + s.wheel[0].dead_events +
         s.wheel[1].dead_events;
}

Status CanWheelEncoder::maybe_send_sync(uint64_t now_us, hal::WheelIncrement* out) {
  if (config_.produce_sync_period_us == 0 || now_us < next_sync_us_) return Status::kWouldBlock;
  CanFrame f;
  f.id = config_.decoder.sync_cob_id;
  if (config_.decoder.sync_has_counter) {
    sync_counter_ = sync_counter_ >= config_.decoder.sync_counter_overflow
                        ? 1
                        : static_cast<uint8_t>(sync_counter_ + 1);
    f.dlc = 1;
    f.data[0] = sync_counter_;
  }
  f.stamp_us = now_us;
  // Keep the SYNC grid; after a long stall skip ahead instead of bursting.
  next_sync_us_ += config_.produce_sync_period_us;
  if (next_sync_us_ <= now_us) next_sync_us_ = now_us + config_.produce_sync_period_us;
  const Status s = bus_.send(f, config_.send_timeout_us);
  if (s != Status::kOk) {
    ++sync_send_failures_;
    // The drives did not see this SYNC either; do not open an epoch for it. A bus-off is
    // reported to the caller, a transient failure is retried at the next period.
    return s == Status::kBusOff ? s : Status::kWouldBlock;
  }
  ++sync_sent_;
  return decoder_.on_frame(f, out);
}

Status CanWheelEncoder::poll(hal::WheelIncrement* out, uint32_t timeout_us) {
  if (!ready_) return Status::kNotReady;
  if (out == nullptr) return Status::kInvalidArgument;
  const uint64_t start = clock_.now_us();
  const uint64_t deadline = start + timeout_us;
  const uint64_t stale_before = stale_events();
  for (;;) {
    uint64_t now = clock_.now_us();
    Status s = maybe_send_sync(now, out);
    if (s == Status::kOk || s == Status::kBusOff) return s;
    if (stale_events() != stale_before) return Status::kStale;
    uint64_t wait_until = deadline;
    if (config_.produce_sync_period_us > 0 && next_sync_us_ < wait_until)
      wait_until = next_sync_us_;
    const uint32_t wait = now < wait_until ? static_cast<uint32_t>(wait_until - now) : 0u;
    CanFrame f;
    s = bus_.receive(&f, wait);
    if (s == Status::kOk) {
      s = decoder_.on_frame(f, out);
      if (s == Status::kOk) return s;
      // An error frame that took the controller bus-off: the owner must know now.
      if (f.is_error() && bus_.state() == hal::CanBusState::kBusOff) return Status::kBusOff;
      if (stale_events() != stale_before) return Status::kStale;
    } else if (s == Status::kTimeout || s == Status::kWouldBlock) {
      if (decoder_.check(clock_.now_us()) == Status::kStale && stale_events() != stale_before)
        return Status::kStale;
    } else {
      return s;  // kBusOff, kDisconnected, kIoError: the owner decides (reopen, report)
    }
    now = clock_.now_us();
    if (now >= deadline) {
      return decoder_.check(now) == Status::kStale ? Status::kStale : Status::kTimeout;
    }
  }
}

}  // namespace poleslam::drivers::can_encoder
