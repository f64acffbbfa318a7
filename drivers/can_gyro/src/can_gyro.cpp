#include "can_gyro/can_gyro.hpp"

namespace poleslam::drivers::can_gyro {

using hal::CanFrame;
using hal::Status;

CanYawRateSensor::CanYawRateSensor(hal::CanBus& bus, const hal::Clock& clock, const Config& config)
    : bus_(bus), clock_(clock), decoder_(config) {}

Status CanYawRateSensor::init(const char** why) {
  const Status s = GyroDecoder::validate(decoder_.config(), why);
  if (s != Status::kOk) return s;
  ready_ = true;
  return Status::kOk;
}

uint64_t CanYawRateSensor::unhealthy_events() const {
  return decoder_.stats().stale_events + decoder_.stats().dead_events;
}

Status CanYawRateSensor::poll(hal::YawRateSample* out, uint32_t timeout_us) {
  if (!ready_) return Status::kNotReady;
  if (out == nullptr) return Status::kInvalidArgument;
  const uint64_t deadline = clock_.now_us() + timeout_us;
  const uint64_t unhealthy_before = unhealthy_events();
  for (;;) {
    uint64_t now = clock_.now_us();
    const uint32_t wait = now < deadline ? static_cast<uint32_t>(deadline - now) : 0u;
    CanFrame f;
    Status s = bus_.receive(&f, wait);
    if (s == Status::kOk) {
      s = decoder_.on_frame(f, out);
      if (s == Status::kOk) return s;
      // An error frame that took the controller bus-off: the owner must know now.
      if (f.is_error() && bus_.state() == hal::CanBusState::kBusOff) return Status::kBusOff;
    } else if (s == Status::kTimeout || s == Status::kWouldBlock) {
      (void)decoder_.check(clock_.now_us());
    } else {
      return s;  // kBusOff, kDisconnected, kIoError: the owner decides (reopen, report)
    }
    if (unhealthy_events() != unhealthy_before) return Status::kStale;
    now = clock_.now_us();
    if (now >= deadline) {
      return decoder_.check(now) == Status::kStale ? Status::kStale : Status::kTimeout;
    }
  }
}

Status GyroTapBus::receive(CanFrame* out, uint32_t timeout_us) {
  const Status s = inner_.receive(out, timeout_us);
  if (s != Status::kOk || out == nullptr) return s;
  hal::YawRateSample y;
  if (decoder_.on_frame(*out, &y) == Status::kOk) {
    if (count_ == kQueueCapacity) {
      head_ = (head_ + 1) % kQueueCapacity;
      --count_;
      ++overflows_;
    }
    queue_[(head_ + count_) % kQueueCapacity] = y;
    ++count_;
  }
  return s;
}

Status GyroTapBus::pop(hal::YawRateSample* out) {
  if (out == nullptr) return Status::kInvalidArgument;
  if (count_ == 0) return Status::kWouldBlock;
  *out = queue_[head_];
  head_ = (head_ + 1) % kQueueCapacity;
  --count_;
  return Status::kOk;
}

}  // namespace poleslam::drivers::can_gyro
