// `poleslam featsim --world FILE --seed S --write-log FILE`: the feature simulator's run of a
// world as a text log (docs/eval.md, docs/log_format.md), for `replay` and other filters.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "command.hpp"
#include "logio/log.hpp"
#include "report.hpp"
#include "sim/feature_simulator.hpp"
#include "suite/run.hpp"
#include "suite/world_source.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "featsim";

int run(int argc, char** argv) {
  CLI::App app{
      "Simulate a world at the level of observations (no beams, no extraction) and "
      "write the run as a text log",
      "poleslam featsim"};
  std::string world_file, log_file;
  uint64_t seed = 1;
  bool json = false;
  app.add_option("--world", world_file, "world YAML (its features: section sets the sensor)")
      ->required();
  app.add_option("--seed", seed, "simulator seed");
  app.add_option("--write-log", log_file, "write the run as a text log (docs/log_format.md)");
  app.add_flag("--json", json, "print one JSON object as the last line of stdout");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }
  sim::WorldConfig world;
  std::string err;
  if (!sim::load_world(world_file, &world, &err)) return fail(kCmd, err, kExitUsage);

  suite::WorldSource src(suite::SimulatorKind::kFeatures, world, seed);
  suite::SensorNoise noise;
  if (!suite::true_noise(suite::SimulatorKind::kFeatures, world, &noise, &err)) {
    return fail(kCmd, err, 1);
  }
  std::ofstream stream;
  std::unique_ptr<logio::LogWriter> log;
  if (!log_file.empty()) {
    stream.open(log_file);
    if (!stream) return fail(kCmd, "cannot write " + log_file, 1);
    log = std::make_unique<logio::LogWriter>(&stream);
    suite::write_log_header(log.get(), world, suite::SimulatorKind::kFeatures, seed, noise);
  }
  suite::SourceTick t;
  int64_t ticks = 0, scans = 0, dropped = 0;
  double end_s = 0.0;
  while (src.next(&t)) {
    if (log) suite::write_log_tick(log.get(), t, ticks == 0);
    ++ticks;
    scans += t.tick.has_scan ? 1 : 0;
    dropped += t.dropped;
    end_s = logio::us_to_seconds(t.tick.stamp_us);
  }
  if (ticks == 0) return fail(kCmd, "the world's path produced no motion", 1);
  if (log) {
    stream.flush();
    if (!log->ok() || !stream) return fail(kCmd, "writing " + log_file + " failed", 1);
  }

  nlohmann::json j;
  j["world"] = world.name;
  j["seed"] = seed;
  j["ticks"] = ticks;
  j["scans"] = scans;
  j["duration_s"] = end_s;
  const sim::FeatureStats& fs = src.feature_stats();
  std::printf("featsim %s, seed %llu: %lld ticks, %lld scans, %.1f s\n", world.name.c_str(),
              static_cast<unsigned long long>(seed), static_cast<long long>(ticks),
              static_cast<long long>(scans), end_s);
  const struct {
    const char* name;
    int64_t value;
  } counts[] = {{"observations", src.observations()},
                {"poles_in_view", fs.poles_in_view},
                {"occluded", fs.occluded},
                {"missed", fs.missed},
                {"detected", fs.detected},
                {"clutter", fs.clutter},
                {"dropped_observations", dropped}};
  for (const auto& c : counts) {
    std::printf("  %-20s %lld\n", c.name, static_cast<long long>(c.value));
    j[c.name] = c.value;
  }
  if (json) std::printf("%s\n", j.dump().c_str());
  return 0;
}

CommandRegistrar reg(kCmd, "simulate a world at observation level and write a text log", &run);

}  // namespace
}  // namespace poleslam::cli
