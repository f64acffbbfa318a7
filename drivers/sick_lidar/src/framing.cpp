#include "sick_lidar/framing.hpp"

#include <cstring>

namespace poleslam::drivers::sick::detail {

void InPlaceFramer::release() {
  if (pending_ == 0) return;
  start_ += pending_;
  pending_ = 0;
  out_size_ = 0;
}

void InPlaceFramer::append(uint8_t* buf, size_t cap, const uint8_t** data, size_t* len) {
  // The framers' scan() keeps end_ - start_ below one telegram here, and their buffers hold
  // two, so compacting always leaves room.
  if (start_ > 0) {
    std::memmove(buf, buf + start_, end_ - start_);
    end_ -= start_;
    start_ = 0;
  }
  const size_t room = cap - end_;
  const size_t n = *len < room ? *len : room;
  std::memcpy(buf + end_, *data, n);
  end_ += n;
  *data += n;
  *len -= n;
}

}  // namespace poleslam::drivers::sick::detail
