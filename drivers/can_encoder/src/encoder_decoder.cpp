#include "can_encoder/encoder_decoder.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>

#include "units/angle.hpp"

namespace poleslam::drivers::can_encoder {

using hal::CanFrame;
using hal::Status;

namespace {

const char* validate_wheel(const WheelConfig& w) {
  if (w.node_id < 1 || w.node_id > 127) return "node_id must be 1..127";
  if (w.tpdo_cob_id > 0x7FF) return "tpdo_cob_id must be an 11-bit identifier";
  if (w.position_bits != 16 && w.position_bits != 24 && w.position_bits != 32)
    return "position_bits must be 16, 24 or 32";
  const int bytes = w.position_bits / 8;
  if (w.position_offset + bytes > 8) return "position bytes exceed the 8 data bytes";
  if (w.direction != 1 && w.direction != -1) return "direction must be +1 or -1";
  if (!(w.counts_per_rev > 0.0) || !std::isfinite(w.counts_per_rev))
    return "counts_per_rev must be > 0";
  if (!(w.gear_ratio > 0.0) || !std::isfinite(w.gear_ratio)) return "gear_ratio must be > 0";
  if (w.sequence_byte < -1 || w.sequence_byte > 7) return "sequence_byte must be -1 or 0..7";
  if (w.sequence_byte >= 0 && canopen::overlaps(w.sequence_byte, 1, w.position_offset, bytes))
    return "sequence_byte overlaps the position bytes";
  return nullptr;
}
}  // namespace

const char* to_string(Fault f) {
  switch (f) {
    case Fault::kNone:
      return "none";
    case Fault::kIgnored:
      return "ignored";
    case Fault::kMalformed:
      return "malformed";
    case Fault::kDuplicate:
      return "duplicate";
    case Fault::kMissing:
      return "missing";
    case Fault::kOutOfOrder:
      return "out_of_order";
    case Fault::kJump:
      return "jump";
    case Fault::kWrap:
      return "wrap";
    case Fault::kStale:
      return "stale";
    case Fault::kDeadDrive:
      return "dead_drive";
    case Fault::kBootUp:
      return "boot_up";
    case Fault::kResync:
      return "resync";
    case Fault::kBusError:
      return "bus_error";
    case Fault::kNoSync:
      return "no_sync";
  }
  return "unknown";
}

Status EncoderDecoder::validate(const Config& c, const char** why) {
  const char* err = validate_wheel(c.left);
  if (err == nullptr) err = validate_wheel(c.right);
  const auto cob = [](const WheelConfig& w) {
    return w.tpdo_cob_id != 0 ? w.tpdo_cob_id : kCobTpdo1 + w.node_id;
  };
  if (err == nullptr && c.left.node_id == c.right.node_id) err = "left and right node_id are equal";
  if (err == nullptr && cob(c.left) == cob(c.right)) err = "left and right TPDO COB-IDs are equal";
  if (err == nullptr && c.sync_cob_id > 0x7FF) err = "sync_cob_id must be an 11-bit identifier";
  if (err == nullptr && c.pairing == Pairing::kSync &&
      (c.sync_cob_id == cob(c.left) || c.sync_cob_id == cob(c.right)))
    err = "sync_cob_id collides with a TPDO COB-ID";
  if (err == nullptr && c.sync_has_counter &&
      (c.sync_counter_overflow < 2 || c.sync_counter_overflow > 240))
    err = "sync_counter_overflow must be 2..240";
  if (err == nullptr && (c.sequence_modulo < 4 || c.sequence_modulo > 256))
    err = "sequence_modulo must be 4..256";
  if (err == nullptr &&
      (!(c.max_wheel_speed_radps > 0.0) || !std::isfinite(c.max_wheel_speed_radps)))
    err = "max_wheel_speed_radps must be > 0";
  if (err == nullptr && (!(c.jump_slack_rad >= 0.0) || !std::isfinite(c.jump_slack_rad)))
    err = "jump_slack_rad must be >= 0";
  if (err == nullptr && c.resync_after < 1) err = "resync_after must be >= 1";
  if (err == nullptr && c.stale_timeout_us == 0) err = "stale_timeout_us must be > 0";
  if (err == nullptr && c.pairing == Pairing::kFreeRunning && c.pair_window_us == 0)
    err = "pair_window_us must be > 0";
  if (why != nullptr) *why = err;
  return err == nullptr ? Status::kOk : Status::kInvalidArgument;
}

EncoderDecoder::EncoderDecoder(const Config& config) : config_(config) {
  config_ok_ = validate(config_, nullptr) == Status::kOk;
  const WheelConfig* wc[2] = {&config_.left, &config_.right};
  for (int s = 0; s < 2; ++s) {
    Wheel& w = wheel_[s];
    w.cob_id = wc[s]->tpdo_cob_id != 0 ? wc[s]->tpdo_cob_id : kCobTpdo1 + wc[s]->node_id;
    w.mask = wc[s]->position_bits == 32 ? 0xFFFFFFFFu : ((1u << wc[s]->position_bits) - 1u);
    int dlc = wc[s]->position_offset + wc[s]->position_bits / 8;
    if (wc[s]->sequence_byte + 1 > dlc) dlc = wc[s]->sequence_byte + 1;
    w.min_dlc = static_cast<uint8_t>(dlc);
    if (config_ok_) {
      w.rad_per_count = static_cast<double>(wc[s]->direction) * units::kTwoPi /
                        (wc[s]->counts_per_rev * wc[s]->gear_ratio);
    }
  }
}

void EncoderDecoder::reset() {
  for (Wheel& w : wheel_) {
    const uint32_t cob = w.cob_id, mask = w.mask;
    const uint8_t min_dlc = w.min_dlc;
    const double rpc = w.rad_per_count;
    w = Wheel{};
    w.cob_id = cob;
    w.mask = mask;
    w.min_dlc = min_dlc;
    w.rad_per_count = rpc;
  }
  have_sync_ = false;
  sync_counter_ = 0;
  for (uint8_t& c : stamp_refused_) c = 0;
  epoch_ = 0;
  epoch_stamp_us_ = 0;
  epoch_emitted_ = false;
  anchored_ = false;
  need_anchor_ = true;
  clock_ = canopen::FrameClock{};
  last_fault_ = Fault::kNone;
}

WheelHealth EncoderDecoder::health(Side side) const {
  const Wheel& w = wheel_[static_cast<int>(side)];
  WheelHealth h;
  h.seen = w.seen;
  h.stale = w.stale;
  h.dead = w.dead;
  h.nmt = w.nmt;
  h.last_sample_us = w.last_rx_us;
  return h;
}

bool EncoderDecoder::healthy() const {
  return wheel_[0].seen && wheel_[1].seen && !any_unhealthy();
}

bool EncoderDecoder::any_unhealthy() const {
  return wheel_[0].stale || wheel_[0].dead || wheel_[1].stale || wheel_[1].dead;
}

double EncoderDecoder::counts_to_rad(Side side, int64_t delta_counts) const {
  return static_cast<double>(delta_counts) * wheel_[static_cast<int>(side)].rad_per_count;
}

bool EncoderDecoder::reject_sequence(WheelStats& ws, unsigned seq_d, unsigned modulo) {
  if (seq_d == 0) {
    ++ws.duplicates;
    note(Fault::kDuplicate);
    return true;
  }
  if (seq_d > modulo / 2) {  // behind the last accepted counter: a late frame
    ++ws.out_of_order;
    note(Fault::kOutOfOrder);
    return true;
  }
  return false;
}

void EncoderDecoder::note(Fault f) {
  if (last_fault_ == Fault::kNone || last_fault_ == Fault::kWrap || last_fault_ == Fault::kIgnored)
    last_fault_ = f;
}

int64_t EncoderDecoder::delta_counts(int side, uint32_t from, uint32_t to) const {
  const Wheel& w = wheel_[side];
  const uint32_t d = (to - from) & w.mask;
  const uint64_t modulus = static_cast<uint64_t>(w.mask) + 1u;
  // Shortest signed distance modulo 2^bits: the counter may wrap in either direction.
  if (d >= modulus / 2) return static_cast<int64_t>(d) - static_cast<int64_t>(modulus);
  return static_cast<int64_t>(d);
}

uint32_t EncoderDecoder::read_position(int side, const CanFrame& f) const {
  const WheelConfig& wc = side == 0 ? config_.left : config_.right;
  return canopen::read_le(f.data, wc.position_offset, wc.position_bits / 8);
}

void EncoderDecoder::invalidate_wheel(int side) {
  Wheel& w = wheel_[side];
  w.epoch.valid = false;
  w.epoch_poisoned = false;
  // A silent, dead or rebooted drive did not count the SYNCs we saw meanwhile: take its next
  // sequence value as the new reference instead of rejecting it (the jump check still applies).
  w.have_seq = false;
  w.seq_run = 0;
  need_anchor_ = true;
}

void EncoderDecoder::update_liveness(uint64_t now_us) {
  const uint64_t now = clock_.advance(now_us);
  for (int s = 0; s < 2; ++s) {
    Wheel& w = wheel_[s];
    WheelStats& ws = stats_.wheel[s];
    const uint64_t last = w.seen ? w.last_rx_us : clock_.start_us;
    if (!w.stale && now > last && now - last > config_.stale_timeout_us) {
      w.stale = true;
      ++ws.stale_events;
      note(Fault::kStale);
      invalidate_wheel(s);
    }
    bool dead = w.heartbeat_seen && w.nmt != NmtState::kOperational;
    if (config_.heartbeat_timeout_us > 0) {
      const uint64_t hb = w.heartbeat_seen ? w.last_heartbeat_us : clock_.start_us;
      if (now > hb && now - hb > config_.heartbeat_timeout_us) dead = true;
    }
    if (dead && !w.dead) {
      ++ws.dead_events;
      note(Fault::kDeadDrive);
      invalidate_wheel(s);
    }
    w.dead = dead;
  }
}

Status EncoderDecoder::check(uint64_t now_us) {
  last_fault_ = Fault::kNone;
  if (!config_ok_) return Status::kInvalidArgument;
  update_liveness(now_us);
  return any_unhealthy() ? Status::kStale : Status::kOk;
}

Status EncoderDecoder::on_frame(const CanFrame& f, hal::WheelIncrement* out) {
  last_fault_ = Fault::kNone;
  if (!config_ok_ || out == nullptr) return Status::kInvalidArgument;
  update_liveness(f.stamp_us);
  Status st = Status::kWouldBlock;
  if (f.is_error()) {
    ++stats_.bus_errors;
    note(Fault::kBusError);
  } else if ((f.id & (CanFrame::kExtendedFlag | CanFrame::kRtrFlag)) != 0 || f.dlc > 8) {
    ++stats_.ignored;
    note(Fault::kIgnored);
  } else {
    const uint32_t id = f.raw_id();
    if (id == wheel_[0].cob_id) {
      st = handle_tpdo(0, f, out);
    } else if (id == wheel_[1].cob_id) {
      st = handle_tpdo(1, f, out);
    } else if (config_.pairing == Pairing::kSync && id == config_.sync_cob_id) {
      st = handle_sync(f);
    } else if (id == kCobHeartbeat + config_.left.node_id) {
      st = handle_heartbeat(0, f);
    } else if (id == kCobHeartbeat + config_.right.node_id) {
      st = handle_heartbeat(1, f);
    } else {
      ++stats_.ignored;
      note(Fault::kIgnored);
    }
  }
  if (st == Status::kWouldBlock && any_unhealthy()) st = Status::kStale;
  return st;
}

Status EncoderDecoder::handle_sync(const CanFrame& f) {
  ++stats_.sync_frames;
  uint64_t advance = 1;
  uint8_t counter = 0;
  if (config_.sync_has_counter) {
    const uint8_t n = config_.sync_counter_overflow;
    if (f.dlc != 1 || f.data[0] < 1 || f.data[0] > n) {
      ++stats_.sync_malformed;
      note(Fault::kMalformed);
      return Status::kMalformed;
    }
    counter = f.data[0];
    if (have_sync_) {
      // CiA 301: the counter runs 1..overflow and restarts at 1.
      const unsigned d = (static_cast<unsigned>(counter) + n - sync_counter_) % n;
      if (d == 0) {
        ++stats_.sync_duplicates;
        note(Fault::kDuplicate);
        return Status::kWouldBlock;
      }
      if (d > n / 2u) {
        ++stats_.sync_out_of_order;
        note(Fault::kOutOfOrder);
        return Status::kWouldBlock;
      }
      advance = d;  // d - 1 SYNCs were missed: counted once the stamp is accepted below
    }
  } else if (f.dlc > 1) {
    ++stats_.sync_malformed;
    note(Fault::kMalformed);
    return Status::kMalformed;
  }
  // Not later than the SYNC before it: a CAN frame takes tens of microseconds on the wire, so
  // two SYNCs can never share a receive stamp; equal stamps would make an interval of 0 s.
  if (have_sync_ && f.stamp_us <= epoch_stamp_us_) {
    ++stats_.sync_out_of_order;
    note(Fault::kOutOfOrder);
    // It did arrive: remember its counter so that the gap it leaves is not also counted missed.
    // (The epoch count still moves on by the whole gap at the next SYNC: the drives saw this
    // SYNC and advanced their own counters.)
    uint8_t* const end = std::end(stamp_refused_);
    if (counter != 0 && std::find(stamp_refused_, end, counter) == end) {
      uint8_t* const free_slot = std::find(stamp_refused_, end, uint8_t{0});
      if (free_slot != end) *free_slot = counter;
    }
    return Status::kWouldBlock;
  }
  // Only now: a SYNC refused for its stamp moves nothing on, so the next one would count the
  // same gap again. The SYNCs inside the gap that arrived but were refused for their stamp are
  // counted as out of order already.
  if (advance > 1) {
    uint64_t missed = advance - 1;
    const uint8_t n = config_.sync_counter_overflow;
    for (const uint8_t c : stamp_refused_) {
      const unsigned d = (static_cast<unsigned>(c) + n - sync_counter_) % n;
      if (c != 0 && d >= 1 && d < advance && missed > 0) --missed;
    }
    if (missed > 0) {
      stats_.sync_missed += missed;
      note(Fault::kMissing);
    }
  }
  for (uint8_t& c : stamp_refused_) c = 0;
  close_epoch();
  epoch_ += advance;
  sync_counter_ = counter;
  epoch_stamp_us_ = f.stamp_us;
  have_sync_ = true;
  epoch_emitted_ = false;
  for (Wheel& w : wheel_) {
    w.epoch.valid = false;
    w.epoch_frames = 0;
    w.epoch_poisoned = false;
  }
  return Status::kWouldBlock;
}

void EncoderDecoder::close_epoch() {
  if (!have_sync_ || epoch_emitted_) return;
  ++stats_.incomplete_epochs;
  for (int s = 0; s < 2; ++s) {
    const Wheel& w = wheel_[s];
    if (w.epoch_frames == 0 && w.seen && !w.stale && !w.dead) {
      ++stats_.wheel[s].missing;
      note(Fault::kMissing);
    }
  }
}

Status EncoderDecoder::handle_heartbeat(int side, const CanFrame& f) {
  Wheel& w = wheel_[side];
  WheelStats& ws = stats_.wheel[side];
  ++ws.heartbeats;
  NmtState state = NmtState::kUnknown;
  if (canopen::parse_heartbeat(f, &state) != Status::kOk) {
    ++ws.malformed;
    note(Fault::kMalformed);
    return Status::kMalformed;
  }
  if (state == NmtState::kBootUp) {
    // A rebooted drive may have restarted its position counter and sequence byte.
    ++ws.boot_ups;
    note(Fault::kBootUp);
    w.ref.valid = false;
    w.have_seq = false;
    w.jump_run = 0;
    w.seq_run = 0;
    invalidate_wheel(side);
  }
  w.nmt = state;
  w.heartbeat_seen = true;
  w.last_heartbeat_us = f.stamp_us;
  update_liveness(f.stamp_us);
  return Status::kWouldBlock;
}

bool EncoderDecoder::accept_sample(int side, uint32_t raw, uint64_t stamp_us, uint64_t rx_us) {
  Wheel& w = wheel_[side];
  WheelStats& ws = stats_.wheel[side];
  const double max_speed = config_.max_wheel_speed_radps;
  if (w.ref.valid) {
    if (stamp_us < w.ref.stamp_us) {
      ++ws.out_of_order;
      note(Fault::kOutOfOrder);
      return false;
    }
    const int64_t d = delta_counts(side, w.ref.raw, raw);
    const double dt_s = static_cast<double>(stamp_us - w.ref.stamp_us) * 1e-6;
    const double rot = std::fabs(static_cast<double>(d) * w.rad_per_count);
    if (rot > max_speed * dt_s + config_.jump_slack_rad) {
      ++ws.jumps;
      note(Fault::kJump);
      // A run of rejected samples that agree with each other means the counter itself moved
      // (drive re-homed, counter preset): re-anchor there instead of rejecting forever.
      bool consistent = false;
      if (w.jump_run > 0 && stamp_us >= w.jump_last.stamp_us) {
        const int64_t dc = delta_counts(side, w.jump_last.raw, raw);
        const double dts = static_cast<double>(stamp_us - w.jump_last.stamp_us) * 1e-6;
        consistent = std::fabs(static_cast<double>(dc) * w.rad_per_count) <=
                     max_speed * dts + config_.jump_slack_rad;
      }
      w.jump_run = consistent ? w.jump_run + 1 : 1;
      w.jump_last.valid = true;
      w.jump_last.raw = raw;
      w.jump_last.stamp_us = stamp_us;
      if (w.jump_run < config_.resync_after) return false;
      note(Fault::kResync);
      need_anchor_ = true;
    } else if ((d > 0 && raw < w.ref.raw) || (d < 0 && raw > w.ref.raw)) {
      ++ws.wraps;
      note(Fault::kWrap);
    }
  }
  w.jump_run = 0;
  w.ref.valid = true;
  w.ref.raw = raw;
  w.ref.stamp_us = stamp_us;
  w.ref.rx_us = rx_us;
  w.last_rx_us = rx_us;
  w.seen = true;
  ++ws.samples_used;
  if (w.stale) {
    w.stale = false;  // the gap cannot be bridged reliably: start a new reference pair
    need_anchor_ = true;
  }
  return true;
}

Status EncoderDecoder::handle_tpdo(int side, const CanFrame& f, hal::WheelIncrement* out) {
  Wheel& w = wheel_[side];
  WheelStats& ws = stats_.wheel[side];
  const WheelConfig& wc = side == 0 ? config_.left : config_.right;
  ++ws.tpdo_frames;
  if (f.dlc < w.min_dlc) {
    ++ws.malformed;
    note(Fault::kMalformed);
    return Status::kMalformed;
  }
  if (w.dead || (config_.heartbeat_timeout_us > 0 && !w.heartbeat_seen)) {
    ++ws.untrusted;
    note(Fault::kDeadDrive);
    return Status::kWouldBlock;
  }
  const uint32_t raw = read_position(side, f);
  const bool has_seq = wc.sequence_byte >= 0;
  const uint8_t seq = has_seq ? f.data[wc.sequence_byte] : 0;
  const unsigned m = config_.sequence_modulo;
  const unsigned seq_d =
      has_seq && w.have_seq ? (static_cast<unsigned>(seq) + m - w.last_seq) % m : 1u;

  if (config_.pairing == Pairing::kSync) {
    if (!have_sync_) {
      ++stats_.no_sync;
      note(Fault::kNoSync);
      return Status::kWouldBlock;
    }
    if (w.epoch_frames < 255) ++w.epoch_frames;
    if (w.epoch_frames > 1) {
      // Second TPDO of one node within one SYNC epoch.
      const bool same = std::memcmp(w.epoch_data, f.data, 8) == 0;
      if (same || (has_seq && w.have_seq && seq_d == 0)) {
        ++ws.duplicates;
        note(Fault::kDuplicate);
      } else {
        ++ws.out_of_order;
        note(Fault::kOutOfOrder);
        // Without a sequence byte we cannot tell which of the two belongs to this SYNC.
        if (!has_seq && !epoch_emitted_) {
          w.epoch.valid = false;
          w.epoch_poisoned = true;
        }
      }
      return Status::kWouldBlock;
    }
    std::memcpy(w.epoch_data, f.data, 8);
    bool realign = false;
    if (has_seq && w.have_seq) {
      const uint64_t elapsed = epoch_ - w.last_seq_epoch;
      if (reject_sequence(ws, seq_d, m)) return Status::kWouldBlock;
      // The drive sends one TPDO per SYNC: its counter must have advanced by the number of
      // SYNC epochs since the last accepted sample. More: the frame belongs to a later SYNC
      // (reordered); fewer: it is a late frame of an earlier SYNC (or the drive skipped SYNCs).
      if (elapsed < m / 2 && seq_d != elapsed) {
        ++ws.out_of_order;
        note(Fault::kOutOfOrder);
        const uint8_t offset = static_cast<uint8_t>((seq + m - epoch_ % m) % m);
        w.seq_run = (w.seq_run > 0 && offset == w.seq_run_offset) ? w.seq_run + 1 : 1;
        w.seq_run_offset = offset;
        if (w.seq_run < config_.resync_after) return Status::kWouldBlock;
        realign = true;  // the drive's counter and our SYNC count disagree for good
      }
    }
    if (!accept_sample(side, raw, epoch_stamp_us_, f.stamp_us)) return Status::kWouldBlock;
    if (realign) {
      note(Fault::kResync);
      need_anchor_ = true;
    }
    w.seq_run = 0;
    if (has_seq) {
      w.have_seq = true;
      w.last_seq = seq;
      w.last_seq_epoch = epoch_;
    }
    w.epoch.valid = true;
    w.epoch.raw = raw;
    w.epoch.stamp_us = epoch_stamp_us_;
    w.epoch.rx_us = f.stamp_us;
    return try_pair(out);
  }

  // Free-running pairing.
  const bool had_tpdo = w.have_last_tpdo;
  const bool was_stale = w.stale;
  const uint64_t gap_us = had_tpdo && f.stamp_us > w.last_tpdo_us ? f.stamp_us - w.last_tpdo_us : 0;
  w.have_last_tpdo = true;
  w.last_tpdo_us = f.stamp_us;
  if (has_seq && w.have_seq) {
    if (reject_sequence(ws, seq_d, m)) return Status::kWouldBlock;
  } else if (!has_seq && w.ref.valid && config_.expected_period_us > 0 && !w.stale) {
    const uint64_t period = config_.expected_period_us;
    if (gap_us < period / 2 && raw == w.ref.raw) {
      ++ws.duplicates;
      note(Fault::kDuplicate);
      return Status::kWouldBlock;
    }
  }
  if (!accept_sample(side, raw, f.stamp_us, f.stamp_us)) return Status::kWouldBlock;
  if (has_seq) {
    if (w.have_seq && seq_d > 1) {
      ws.missing += seq_d - 1;
      note(Fault::kMissing);
    }
    w.have_seq = true;
    w.last_seq = seq;
  }
  if (!has_seq && config_.expected_period_us > 0 && had_tpdo && !was_stale) {
    const uint64_t period = config_.expected_period_us;
    if (gap_us > period + period / 2) {
      ws.missing += (gap_us + period / 2) / period - 1;
      note(Fault::kMissing);
    }
  }
  if (w.epoch.valid) {
    ++stats_.unpaired;  // the previous sample of this wheel never found a partner
  }
  w.epoch.valid = true;
  w.epoch.raw = raw;
  w.epoch.stamp_us = f.stamp_us;
  w.epoch.rx_us = f.stamp_us;
  return try_pair(out);
}

Status EncoderDecoder::try_pair(hal::WheelIncrement* out) {
  Wheel& l = wheel_[0];
  Wheel& r = wheel_[1];
  if (!l.epoch.valid || !r.epoch.valid) return Status::kWouldBlock;
  if (any_unhealthy()) return Status::kWouldBlock;
  uint64_t t = 0;
  if (config_.pairing == Pairing::kSync) {
    if (epoch_emitted_) return Status::kWouldBlock;
    epoch_emitted_ = true;
    t = epoch_stamp_us_;
  } else {
    const uint64_t tl = l.epoch.stamp_us, tr = r.epoch.stamp_us;
    const uint64_t diff = tl > tr ? tl - tr : tr - tl;
    if (diff > config_.pair_window_us) {
      ++stats_.unpaired;  // the older one can never pair now
      (tl < tr ? l : r).epoch.valid = false;
      return Status::kWouldBlock;
    }
    t = tl > tr ? tl : tr;
    l.epoch.valid = false;
    r.epoch.valid = false;
  }
  const uint32_t lraw = l.epoch.raw;
  const uint32_t rraw = r.epoch.raw;
  if (anchored_ && !need_anchor_ && t <= anchor_stamp_us_) {
    // A pair no later than the last one (samples sharing a stamp): no time has passed, so it
    // cannot be an increment. The anchor stays, so its rotation goes into the next one.
    ++stats_.stamp_not_advanced;
    note(Fault::kOutOfOrder);
    return Status::kWouldBlock;
  }
  if (!anchored_ || need_anchor_) {
    if (anchored_) {
      ++stats_.resyncs;
      note(Fault::kResync);
    }
    ++stats_.anchors;
    anchored_ = true;
    need_anchor_ = false;
    anchor_raw_[0] = lraw;
    anchor_raw_[1] = rraw;
    anchor_stamp_us_ = t;
    return Status::kWouldBlock;
  }
  out->stamp_us = t;
  out->left_rad = counts_to_rad(Side::kLeft, delta_counts(0, anchor_raw_[0], lraw));
  out->right_rad = counts_to_rad(Side::kRight, delta_counts(1, anchor_raw_[1], rraw));
  out->dt_s = static_cast<double>(t - anchor_stamp_us_) * 1e-6;
  anchor_raw_[0] = lraw;
  anchor_raw_[1] = rraw;
  anchor_stamp_us_ = t;
  ++stats_.increments;
  return Status::kOk;
}

}  // namespace poleslam::drivers::can_encoder
