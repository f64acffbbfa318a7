// platform/cli/main.cpp: `poleslam <command> ...` dispatcher.
#include <cstdio>
#include <cstring>
#include <string>

#include "command.hpp"

namespace poleslam::cli {
namespace {
struct Entry {
  const char* name;
  const char* summary;
  CommandFn fn;
};
constexpr int kMaxCommands = 32;
Entry g_commands[kMaxCommands];
int g_count = 0;

void usage(FILE* to) {
  std::fprintf(to,
               "usage: poleslam <command> [options]   (poleslam <command> --help)\n\ncommands:\n");
  for (int i = 0; i < g_count; ++i) {
    std::fprintf(to, "  %-14s %s\n", g_commands[i].name, g_commands[i].summary);
  }
  std::fprintf(to,
               "\nfilter settings: poleslam config (docs/config.md); --param NAME=VALUE and "
               "--config FILE.yaml\n"
               "\nexit codes: 0 ok; 1 runtime failure (unreadable or malformed input, backend "
               "error);\n  2 bad option, setting or configuration file; 3 the run completed but no "
               "pose was scored\n  (no truth to compare with: sim, replay)\n");
}
}  // namespace

CommandRegistrar::CommandRegistrar(const char* name, const char* summary, CommandFn fn) {
  if (g_count < kMaxCommands) g_commands[g_count++] = Entry{name, summary, fn};
}

}  // namespace poleslam::cli

int main(int argc, char** argv) {
  using namespace poleslam::cli;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  for (int i = 0; i < g_count; ++i) {
    if (std::strcmp(argv[1], g_commands[i].name) == 0) {
      std::string prog = std::string("poleslam ") + argv[1];
      argv[1] = prog.data();
      return g_commands[i].fn(argc - 1, argv + 1);
    }
  }
  std::fprintf(stderr, "poleslam: unknown command '%s'\n", argv[1]);
  usage(stderr);
  return 2;
}
