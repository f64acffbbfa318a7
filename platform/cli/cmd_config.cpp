// `poleslam config`: the filter settings (the table in estimator/config_table.hpp) as a listing,
// as a YAML document that --config reads back, or as docs/config.md.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "estimator/config_table.hpp"
#include "report.hpp"
#include "settings/filter_settings.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "config";

int run(int argc, char** argv) {
  CLI::App app{
      "List the filter settings: name, value, unit, valid range, meaning (docs/config.md). With "
      "--config / --param: the values they give, after checking them.",
      "poleslam config"};
  bool yaml = false, markdown = false;
  FilterOptions opts;
  opts.add_to(&app);
  auto* y =
      app.add_flag("--yaml", yaml, "print a complete commented YAML document (--config reads it)");
  app.add_flag("--markdown", markdown, "print docs/config.md (generated from the table)")
      ->excludes(y);
  app.footer(kExitCodesHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }
  if (markdown) {
    std::fputs(settings::markdown().c_str(), stdout);
    return kExitOk;
  }
  estimator::FilterConfig cfg;
  std::string err;
  if (!opts.apply(&cfg, &err)) return fail(kCmd, err, kExitUsage);
  estimator::SettingError bad;
  if (estimator::validate_settings(cfg, &bad) != estimator::Status::kOk) {
    return fail(kCmd, bad.text, kExitUsage);
  }
  std::fputs((yaml ? settings::to_yaml(cfg) : settings::listing(cfg)).c_str(), stdout);
  return kExitOk;
}

CommandRegistrar reg(kCmd, "list the filter settings (--yaml: a config file, --markdown: docs)",
                     &run);

}  // namespace
}  // namespace poleslam::cli
