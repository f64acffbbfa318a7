#include "can_log/replay_can_bus.hpp"

#include <cstring>
#include <utility>

namespace poleslam::drivers::can_log {

using hal::CanFrame;
using hal::Status;

ReplayCanBus::ReplayCanBus(std::vector<CandumpRecord> records, std::string_view iface,
                           size_t max_sent)
    : records_(std::move(records)), max_sent_(max_sent) {
  const size_t len =
      iface.size() < CandumpRecord::kMaxIfaceLen ? iface.size() : CandumpRecord::kMaxIfaceLen;
  if (len > 0) std::memcpy(iface_, iface.data(), len);  // empty views may hold nullptr
  sent_.reserve(max_sent_);
}

void ReplayCanBus::rewind() {
  next_ = 0;
  sent_.clear();
  state_ = hal::CanBusState::kErrorActive;
  stats_ = hal::CanBusStats{};
}

Status ReplayCanBus::send(const CanFrame& frame, uint32_t /*timeout_us*/) {
  if (state_ == hal::CanBusState::kBusOff) {
    ++stats_.tx_errors;
    return Status::kBusOff;
  }
  if (sent_.size() >= max_sent_) {
    ++stats_.tx_errors;
    return Status::kOverflow;
  }
  sent_.push_back(frame);
  ++stats_.tx_frames;
  return Status::kOk;
}

Status ReplayCanBus::receive(CanFrame* out, uint32_t /*timeout_us*/) {
  if (out == nullptr) return Status::kInvalidArgument;
  while (next_ < records_.size()) {
    const CandumpRecord& r = records_[next_++];
    if (iface_[0] != '\0' && std::strncmp(iface_, r.iface, sizeof(iface_)) != 0) continue;
    *out = r.frame;
    clock_.advance_to(r.frame.stamp_us);
    ++stats_.rx_frames;
    hal::apply_error_frame(r.frame, &state_, &stats_);
    return Status::kOk;
  }
  return Status::kDisconnected;  // end of the log
}

}  // namespace poleslam::drivers::can_log
