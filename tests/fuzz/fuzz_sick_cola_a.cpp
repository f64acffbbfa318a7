// libFuzzer: CoLa A framer (chunked by the first byte) + message parser + LMDscandata decoder.
#include <cstddef>
#include <cstdint>

#include "sick_fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static sick_fuzz::ColaAFramer framer;
  return sick_fuzz::fuzz_cola(framer, sick_fuzz::ColaVariant::kA, data, size);
}
