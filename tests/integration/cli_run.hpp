// Runs build/bin/poleslam as a user would (the CLI contract tests).
#pragma once

#include <doctest/doctest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cstdio>
#include <fstream>
#include <string>

namespace poleslam::test {

struct Outcome {
  int exit_code = -1;
  bool signalled = false;
  std::string output;  // stdout + stderr
};

/// `PROGRAM ARGS 2>&1`.
inline Outcome run_program(const std::string& program, const std::string& args) {
  Outcome o;
  const std::string cmd = program + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) o.output.append(buf.data(), n);
  const int status = ::pclose(p);
  o.signalled = WIFSIGNALED(status);
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  return o;
}

#ifdef POLESLAM_CLI_PATH
/// `poleslam ARGS 2>&1`.
inline Outcome run_cli(const std::string& args) {
  return run_program(POLESLAM_CLI_PATH, args);
}
#endif

/// A file under /tmp named after this process, holding `content`.
inline std::string temp_file(const std::string& name, const std::string& content) {
  const std::string path = "/tmp/poleslam_test_cli_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << content;
  return path;
}

/// The last line of the output (where --json puts its object).
inline std::string last_line(const std::string& output) {
  size_t end = output.size();
  while (end > 0 && output[end - 1] == '\n') --end;
  const size_t start = output.rfind('\n', end == 0 ? 0 : end - 1);
  return output.substr(start == std::string::npos ? 0 : start + 1,
                       end - (start == std::string::npos ? 0 : start + 1));
}

}  // namespace poleslam::test
