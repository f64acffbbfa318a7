// platform/cli/command.hpp: subcommands of `poleslam` register themselves here.
//
// Each cmd_<name>.cpp defines one subcommand and a static CommandRegistrar; main.cpp only
// dispatches. A subcommand returns the process exit code (0 ok, 1 runtime failure, 2 usage).
#pragma once

namespace poleslam::cli {

using CommandFn = int (*)(int argc, char** argv);  // argv[0] is "poleslam <name>"

struct CommandRegistrar {
  CommandRegistrar(const char* name, const char* summary, CommandFn fn);
};

}  // namespace poleslam::cli
