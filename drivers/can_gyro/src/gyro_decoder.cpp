#include "can_gyro/gyro_decoder.hpp"

#include <cmath>
#include <cstddef>

namespace poleslam::drivers::can_gyro {

using hal::CanFrame;
using hal::Status;

namespace {

// The 8-bit sequence counter: a step of more than half its range is a frame from the past.
constexpr unsigned kSeqModulo = 256;

}  // namespace

const char* to_string(Fault f) {
  // In the enum's order (a static_assert below keeps them in step).
  static constexpr const char* kNames[] = {
      "none",        "ignored",   "malformed", "duplicate", "missing", "out_of_order", "same_stamp",
      "implausible", "saturated", "stale",     "dead_node", "boot_up", "bus_error"};
  static_assert(sizeof(kNames) / sizeof(kNames[0]) == static_cast<size_t>(Fault::kBusError) + 1);
  const auto i = static_cast<size_t>(f);
  return i < sizeof(kNames) / sizeof(kNames[0]) ? kNames[i] : "unknown";
}

Status GyroDecoder::validate(const Config& c, const char** why) {
  const char* err = nullptr;
  const int bytes = c.rate_bits / 8;
  if (c.cob_id > 0x7FF) {
    err = "cob_id must be an 11-bit identifier";
  } else if (c.rate_bits != 16 && c.rate_bits != 32) {
    err = "rate_bits must be 16 or 32";
  } else if (c.rate_offset + bytes > 8) {
    err = "rate_offset + rate_bits/8 exceeds the 8 data bytes";
  } else if (!(c.rate_lsb_radps > 0.0) || !std::isfinite(c.rate_lsb_radps)) {
    err = "rate_lsb_radps must be finite and > 0";
  } else if (c.direction != 1 && c.direction != -1) {
    err = "direction must be +1 or -1";
  } else if (c.sequence_byte < -1 || c.sequence_byte > 7) {
    err = "sequence_byte must be -1 or 0..7";
  } else if (c.sequence_byte >= 0 && canopen::overlaps(c.sequence_byte, 1, c.rate_offset, bytes)) {
    err = "sequence_byte overlaps the rate bytes";
  } else if (!(c.max_rate_radps > 0.0) || !std::isfinite(c.max_rate_radps)) {
    err = "max_rate_radps must be finite and > 0";
  } else if (c.node_id > 127) {
    err = "node_id must be 0 (no heartbeat) or 1..127";
  } else if (c.heartbeat_timeout_us > 0 && c.node_id == 0) {
    err = "heartbeat_timeout_us needs a node_id";
  } else if (c.node_id != 0 && c.cob_id == kCobHeartbeat + c.node_id) {
    err = "cob_id collides with the heartbeat COB-ID of node_id";
  } else if (c.latency_us > kMaxLatencyUs) {
    err = "latency_us must be at most 500000 (0.5 s)";
  }
  if (why != nullptr) *why = err;
  return err == nullptr ? Status::kOk : Status::kInvalidArgument;
}

GyroDecoder::GyroDecoder(const Config& config) : config_(config) {
  config_ok_ = validate(config_, nullptr) == Status::kOk;
  if (!config_ok_) return;
  int dlc = config_.rate_offset + config_.rate_bits / 8;
  if (config_.sequence_byte + 1 > dlc) dlc = config_.sequence_byte + 1;
  min_dlc_ = static_cast<uint8_t>(dlc);
  count_max_ = (int64_t{1} << (config_.rate_bits - 1)) - 1;
  count_min_ = -count_max_ - 1;
}

void GyroDecoder::reset() {
  have_order_ = false;
  last_order_us_ = 0;
  gap_ref_ = false;
  have_seq_ = false;
  last_seq_ = 0;
  seen_ = false;
  last_sample_us_ = 0;
  stale_ = false;
  dead_ = false;
  heartbeat_seen_ = false;
  last_heartbeat_us_ = 0;
  nmt_ = NmtState::kUnknown;
  clock_ = canopen::FrameClock{};
  last_fault_ = Fault::kNone;
}

bool GyroDecoder::healthy() const {
  return seen_ && !stale_ && !dead_;
}

double GyroDecoder::counts_to_radps(int64_t counts) const {
  return static_cast<double>(config_.direction) * static_cast<double>(counts) *
         config_.rate_lsb_radps;
}

void GyroDecoder::note(Fault f) {
  if (last_fault_ == Fault::kNone || last_fault_ == Fault::kIgnored) last_fault_ = f;
}

void GyroDecoder::forget_continuity() {
  // Across silence, death or a reboot the sequence byte may have wrapped or restarted and the
  // frames in the gap are accounted for by stale/dead events, not as missing frames. The stamp
  // reference stays: emitted stamps must keep increasing.
  have_seq_ = false;
  gap_ref_ = false;
}

void GyroDecoder::update_liveness(uint64_t now_us) {
  const uint64_t now = clock_.advance(now_us);
  if (config_.stale_timeout_us > 0 && !stale_) {
    const uint64_t last = seen_ ? last_sample_us_ : clock_.start_us;
    if (now > last && now - last > config_.stale_timeout_us) {
      stale_ = true;
      ++stats_.stale_events;
      note(Fault::kStale);
      forget_continuity();
    }
  }
  bool dead = heartbeat_seen_ && nmt_ != NmtState::kOperational;
  if (config_.heartbeat_timeout_us > 0) {
    const uint64_t hb = heartbeat_seen_ ? last_heartbeat_us_ : clock_.start_us;
    if (now > hb && now - hb > config_.heartbeat_timeout_us) dead = true;
  }
  if (dead && !dead_) {
    ++stats_.dead_events;
    note(Fault::kDeadNode);
    forget_continuity();
  }
  dead_ = dead;
}

Status GyroDecoder::check(uint64_t now_us) {
  last_fault_ = Fault::kNone;
  if (!config_ok_) return Status::kInvalidArgument;
  update_liveness(now_us);
  return stale_ || dead_ ? Status::kStale : Status::kOk;
}

Status GyroDecoder::on_frame(const CanFrame& f, hal::YawRateSample* out) {
  last_fault_ = Fault::kNone;
  if (!config_ok_ || out == nullptr) return Status::kInvalidArgument;
  update_liveness(f.stamp_us);
  if (f.is_error()) {
    ++stats_.ignored;
    ++stats_.bus_errors;
    note(Fault::kBusError);
    return Status::kWouldBlock;
  }
  // An RTR with our id is a request for the TPDO, not data; an extended id merely sharing our
  // low bits is another device's.
  if ((f.id & (CanFrame::kExtendedFlag | CanFrame::kRtrFlag)) != 0 || f.dlc > 8) {
    ++stats_.ignored;
    note(Fault::kIgnored);
    return Status::kWouldBlock;
  }
  const uint32_t id = f.raw_id();
  if (id == config_.cob_id) return handle_rate(f, out);
  if (config_.node_id != 0 && id == kCobHeartbeat + config_.node_id) return handle_heartbeat(f);
  ++stats_.ignored;
  note(Fault::kIgnored);
  return Status::kWouldBlock;
}

Status GyroDecoder::handle_heartbeat(const CanFrame& f) {
  ++stats_.heartbeats;
  NmtState state = NmtState::kUnknown;
  if (canopen::parse_heartbeat(f, &state) != Status::kOk) {
    ++stats_.malformed;
    note(Fault::kMalformed);
    return Status::kMalformed;
  }
  if (state == NmtState::kBootUp) {
    ++stats_.boot_ups;
    note(Fault::kBootUp);
    forget_continuity();
  }
  nmt_ = state;
  // A late heartbeat must not move the supervision deadline backwards.
  if (!heartbeat_seen_ || f.stamp_us > last_heartbeat_us_) last_heartbeat_us_ = f.stamp_us;
  heartbeat_seen_ = true;
  update_liveness(f.stamp_us);
  return Status::kWouldBlock;
}

int64_t GyroDecoder::read_counts(const CanFrame& f) const {
  const uint32_t v = canopen::read_le(f.data, config_.rate_offset, config_.rate_bits / 8);
  // Two's complement by arithmetic, not by a narrowing cast (implementation-defined in C++17).
  int64_t counts = static_cast<int64_t>(v);
  if (counts > count_max_) counts -= int64_t{1} << config_.rate_bits;
  return counts;
}

Status GyroDecoder::handle_rate(const CanFrame& f, hal::YawRateSample* out) {
  ++stats_.rate_frames;
  if (f.dlc < min_dlc_) {
    ++stats_.malformed;
    note(Fault::kMalformed);
    return Status::kMalformed;
  }
  if (dead_ || (config_.heartbeat_timeout_us > 0 && !heartbeat_seen_)) {
    ++stats_.untrusted;
    note(Fault::kDeadNode);
    return Status::kWouldBlock;
  }
  // Order: the sequence byte first (it tells a duplicate from a late frame exactly), then the
  // receive stamp.
  const bool has_seq = config_.sequence_byte >= 0;
  const uint8_t seq = has_seq ? f.data[config_.sequence_byte] : 0;
  unsigned seq_d = 1;
  if (has_seq && have_seq_) {
    seq_d = (static_cast<unsigned>(seq) + kSeqModulo - last_seq_) % kSeqModulo;
    if (seq_d == 0) {
      ++stats_.duplicates;
      note(Fault::kDuplicate);
      return Status::kWouldBlock;
    }
    if (seq_d > kSeqModulo / 2) {
      ++stats_.out_of_order;
      note(Fault::kOutOfOrder);
      return Status::kWouldBlock;
    }
  }
  if (have_order_ && f.stamp_us <= last_order_us_) {
    // The sequence says new, the stamp says not: refused, but the frame did arrive, so the
    // sequence moves on past it (else the next frame would count it as missing as well).
    if (has_seq) {
      if (have_seq_) stats_.missing += seq_d - 1;
      have_seq_ = true;
      last_seq_ = seq;
    }
    if (f.stamp_us < last_order_us_) {
      ++stats_.out_of_order;
      note(Fault::kOutOfOrder);
    } else {
      ++stats_.same_stamp;
      note(Fault::kSameStamp);
    }
    return Status::kWouldBlock;
  }

  // In order: the new reference for order, sequence and gap counting, whatever its reading.
  uint64_t lost = 0;
  if (has_seq) {
    if (have_seq_) lost = seq_d - 1;
  } else if (config_.expected_period_us > 0 && gap_ref_) {
    const uint64_t period = config_.expected_period_us;
    const uint64_t gap_us = f.stamp_us - last_order_us_;
    if (gap_us > period + period / 2) lost = (gap_us + period / 2) / period - 1;
  }
  stats_.missing += lost;
  have_order_ = true;
  last_order_us_ = f.stamp_us;
  gap_ref_ = true;
  if (has_seq) {
    have_seq_ = true;
    last_seq_ = seq;
  }

  const int64_t counts = read_counts(f);
  Status st = Status::kWouldBlock;
  if (counts == count_min_ || counts == count_max_) {
    ++stats_.saturated;
    note(Fault::kSaturated);
  } else {
    const double rate = counts_to_radps(counts);
    // Written so that a NaN or an infinity (huge rate_lsb_radps) fails it too.
    if (!(std::fabs(rate) <= config_.max_rate_radps)) {
      ++stats_.implausible;
      note(Fault::kImplausible);
    } else {
      // When the rate was true: the configured latency before the frame arrived.
      out->stamp_us = f.stamp_us > config_.latency_us ? f.stamp_us - config_.latency_us : 0;
      out->rate_radps = rate;
      seen_ = true;
      last_sample_us_ = f.stamp_us;
      stale_ = false;
      ++stats_.samples;
      st = Status::kOk;
    }
  }
  if (lost > 0) note(Fault::kMissing);
  return st;
}

}  // namespace poleslam::drivers::can_gyro
