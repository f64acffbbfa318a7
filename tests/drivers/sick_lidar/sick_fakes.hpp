// The SICK tests' shared pieces: the fakes they use (from tests/fakes) and a framer feed loop
// shared by the framer tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fakes/fake_clock.hpp"
#include "fakes/scripted_stream.hpp"
#include "sick_lidar/framing.hpp"

namespace poleslam::test {

/// Feeds `bytes` to a framer in pieces cut at `cuts` (sorted offsets) and counts events.
struct FrameCounts {
  int telegrams = 0, rejected = 0, acks = 0, naks = 0;
};

/// Feeds `bytes` to `framer` in pieces cut at `cuts` (sorted offsets), calling `on_event(ev)`
/// for every event but kNeedMore. @return bytes left unconsumed (a framer must take them all).
template <class Framer, class OnEvent>
size_t feed_pieces(Framer& framer, const std::vector<uint8_t>& bytes, std::vector<size_t> cuts,
                   OnEvent on_event) {
  size_t left = 0;
  cuts.push_back(bytes.size());
  size_t from = 0;
  for (size_t cut : cuts) {
    const uint8_t* p = bytes.data() + from;
    size_t len = cut - from;
    for (;;) {
      const drivers::sick::FrameEvent ev = framer.feed(&p, &len);
      if (ev == drivers::sick::FrameEvent::kNeedMore) break;
      on_event(ev);
    }
    left += len;
    from = cut;
  }
  return left;
}

}  // namespace poleslam::test
