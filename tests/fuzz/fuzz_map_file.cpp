// libFuzzer: the map file reader on arbitrary bytes. Properties: never crashes or reads out of
// bounds; a map it accepts encodes again, and that text decodes to the same poles.
#include <cstddef>
#include <cstdint>
#include <string>

#include "mapio/map_file.hpp"

namespace mapio = poleslam::mapio;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mapio::PoleMap map;
  std::string err;
  if (!mapio::decode_map(text, "fuzz.map", &map, &err)) {
    if (err.empty()) __builtin_trap();  // a refusal always says why
    return 0;
  }
  std::string again;
  if (!mapio::encode_map(map, &again, &err)) __builtin_trap();  // accepted = writable
  mapio::PoleMap back;
  if (!mapio::decode_map(again, "again.map", &back, &err)) __builtin_trap();
  if (back.poles.size() != map.poles.size()) __builtin_trap();
  for (size_t i = 0; i < map.poles.size(); ++i) {
    if (back.poles[i].x_m != map.poles[i].x_m || back.poles[i].id != map.poles[i].id) {
      __builtin_trap();
    }
  }
  return 0;
}
