#include "emulators/can_encoder_emulator.hpp"

#include <cmath>

#include "units/angle.hpp"

namespace poleslam::emulators {

using hal::CanFrame;
using hal::Status;

namespace {
constexpr uint32_t kCobSync = 0x080;
constexpr uint32_t kCobTpdo1 = 0x180;
constexpr uint32_t kCobHeartbeat = 0x700;
}  // namespace

CanEncoderEmulator::CanEncoderEmulator(const CanEncoderEmulatorConfig& config) : config_(config) {}

Status CanEncoderEmulator::inject(const FaultSpec& fault) {
  if (fault_count_ >= kMaxFaults) return Status::kOverflow;
  if (fault.side < 0 || fault.side > 1) return Status::kInvalidArgument;
  faults_[fault_count_++] = fault;
  return Status::kOk;
}

bool CanEncoderEmulator::active(InjectedFault kind, int side) const {
  for (size_t i = 0; i < fault_count_; ++i) {
    const FaultSpec& f = faults_[i];
    if (f.kind != kind) continue;
    const bool sync_fault =
        kind == InjectedFault::kDropSync || kind == InjectedFault::kDuplicateSync;
    if (!sync_fault && f.side != side) continue;
    if (tick_ >= f.at_tick && tick_ - f.at_tick < f.ticks) return true;
  }
  return false;
}

uint32_t CanEncoderEmulator::counts_for(int side, double angle_rad) const {
  const EmulatedDrive& d = side == 0 ? config_.left : config_.right;
  const double counts = static_cast<double>(d.direction) * angle_rad * d.counts_per_rev *
                        d.gear_ratio / units::kTwoPi;
  // Two's complement wrap of a (possibly negative) count, then to the counter width.
  const int64_t c = static_cast<int64_t>(std::llround(counts));
  const uint32_t mask = d.position_bits >= 32 ? 0xFFFFFFFFu : ((1u << d.position_bits) - 1u);
  return (d.initial_counts + static_cast<uint32_t>(static_cast<uint64_t>(c))) & mask;
}

void CanEncoderEmulator::make_tpdo(int side, double angle_rad, uint64_t stamp_us, CanFrame* f) {
  const EmulatedDrive& d = side == 0 ? config_.left : config_.right;
  uint32_t counts = counts_for(side, angle_rad - angle_offset_[side]);
  for (size_t i = 0; i < fault_count_; ++i) {
    const FaultSpec& fs = faults_[i];
    if (fs.kind == InjectedFault::kJump && fs.side == side && tick_ >= fs.at_tick &&
        tick_ - fs.at_tick < fs.ticks) {
      counts += static_cast<uint32_t>(fs.jump_counts);
    }
  }
  *f = CanFrame{};
  f->id = kCobTpdo1 + d.node_id;
  const int bytes = d.position_bits / 8;
  int dlc = d.position_offset + bytes;
  for (int i = 0; i < bytes; ++i) {
    f->data[d.position_offset + i] = static_cast<uint8_t>(counts >> (8 * i));
  }
  if (d.sequence_byte >= 0) {
    f->data[d.sequence_byte] = seq_[side];
    seq_[side] = static_cast<uint8_t>((seq_[side] + 1u) % config_.sequence_modulo);
    if (d.sequence_byte + 1 > dlc) dlc = d.sequence_byte + 1;
  }
  f->dlc = static_cast<uint8_t>(dlc > 8 ? 8 : dlc);
  f->stamp_us = stamp_us + d.tpdo_delay_us;
}

size_t CanEncoderEmulator::step(const EncoderSample& s, CanFrame* out, size_t cap) {
  if (out == nullptr || cap < kMaxFramesPerStep) return 0;
  size_t n = 0;
  const double angle[2] = {s.left_angle_rad, s.right_angle_rad};
  if (config_.send_sync) {
    CanFrame sync;
    sync.id = kCobSync;
    if (config_.sync_has_counter) {
      sync_counter_ = sync_counter_ >= config_.sync_counter_overflow
                          ? 1
                          : static_cast<uint8_t>(sync_counter_ + 1);
      sync.dlc = 1;
      sync.data[0] = sync_counter_;
    }
    sync.stamp_us = s.stamp_us;
    if (!active(InjectedFault::kDropSync, 0)) {
      out[n++] = sync;
      if (active(InjectedFault::kDuplicateSync, 0)) {
        out[n] = sync;
        out[n].stamp_us += 50;
        ++n;
      }
    }
  }
  for (int side = 0; side < 2; ++side) {
    if (active(InjectedFault::kBootUp, side)) {
      // The drive restarts: position counter back to its initial value, sequence to 0.
      bool first = false;
      for (size_t i = 0; i < fault_count_; ++i)
        first = first || (faults_[i].kind == InjectedFault::kBootUp && faults_[i].side == side &&
                          faults_[i].at_tick == tick_);
      if (first) {
        angle_offset_[side] = angle[side];
        seq_[side] = 0;
        CanFrame hb;
        hb.id = kCobHeartbeat + (side == 0 ? config_.left.node_id : config_.right.node_id);
        hb.dlc = 1;
        hb.data[0] = 0x00;
        hb.stamp_us = s.stamp_us + 100;
        out[n++] = hb;
      }
    }
    if (active(InjectedFault::kSilence, side) || active(InjectedFault::kNotOperational, side)) {
      continue;
    }
    CanFrame f;
    make_tpdo(side, angle[side], s.stamp_us, &f);
    if (active(InjectedFault::kDrop, side)) continue;
    if (active(InjectedFault::kReorder, side) && !held_valid_[side]) {
      held_[side] = f;  // delivered after the next tick's TPDO
      held_valid_[side] = true;
      continue;
    }
    out[n++] = f;
    if (active(InjectedFault::kDuplicate, side)) {
      out[n] = f;
      out[n].stamp_us += 20;
      ++n;
    }
    if (held_valid_[side]) {
      out[n] = held_[side];
      out[n].stamp_us = f.stamp_us + 10;
      ++n;
      held_valid_[side] = false;
    }
  }
  if (config_.heartbeat_period_us > 0) {
    if (!heartbeat_started_ || s.stamp_us >= next_heartbeat_us_) {
      heartbeat_started_ = true;
      next_heartbeat_us_ = s.stamp_us + config_.heartbeat_period_us;
      for (int side = 0; side < 2; ++side) {
        if (active(InjectedFault::kSilence, side)) continue;
        CanFrame hb;
        hb.id = kCobHeartbeat + (side == 0 ? config_.left.node_id : config_.right.node_id);
        hb.dlc = 1;
        hb.data[0] = active(InjectedFault::kNotOperational, side) ? 0x7F : 0x05;
        hb.stamp_us = s.stamp_us + config_.heartbeat_delay_us + static_cast<uint64_t>(side) * 10u;
        out[n++] = hb;
      }
    }
  }
  ++tick_;
  return n;
}

Status CanEncoderEmulator::send_step(const EncoderSample& s, hal::CanBus& bus,
                                     uint32_t timeout_us) {
  CanFrame frames[kMaxFramesPerStep];
  const size_t n = step(s, frames, kMaxFramesPerStep);
  Status first = Status::kOk;
  for (size_t i = 0; i < n; ++i) {
    const Status st = bus.send(frames[i], timeout_us);
    if (st != Status::kOk && first == Status::kOk) first = st;
  }
  return first;
}

}  // namespace poleslam::emulators
