// Helpers shared by all test executables.
#pragma once

#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace poleslam::test {

/// Marks this executable as skipped (see test_main.cpp). The caller returns from its test.
void request_skip(const char* why);
const char* skip_reason();

/// Path of a file under tests/data (travels with the repository).
inline std::string data_path(const std::string& rel) {
  return std::string(POLESLAM_TEST_DATA_DIR) + "/" + rel;
}

/// Path of a file under ../shared/data (absent on a user's clone: check before use).
inline std::string shared_data_path(const std::string& rel) {
  return std::string(POLESLAM_SHARED_DATA_DIR) + "/" + rel;
}

inline std::vector<uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)),
                              std::istreambuf_iterator<char>());
}

}  // namespace poleslam::test
