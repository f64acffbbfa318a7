#include "suite/evaluate.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>
#include <thread>

#include "pipeline/slam_runner.hpp"

namespace poleslam::suite {
namespace {

/// Calls fn(i) for i in [0, n) on `threads` threads; which thread runs which i does not matter
/// because fn writes only its own slot.
template <typename Fn>
void parallel_for(size_t n, int32_t threads, Fn&& fn) {
  const size_t t =
      std::max<size_t>(1, std::min<size_t>(n, static_cast<size_t>(std::max(threads, 1))));
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) fn(i);
  };
  std::vector<std::thread> pool;
  for (size_t k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

/// How bad a value is: larger is worse; NaN (nothing to measure, e.g. no map) is the worst.
double badness(double v, bool higher_is_worse) {
  if (std::isnan(v)) return std::numeric_limits<double>::infinity();
  return higher_is_worse ? v : -v;
}

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  if (v == std::floor(v) && std::fabs(v) < 1e9) {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.4g", v);
  }
  return buf;
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

const char* outcome_name(GoalResult::Outcome o) {
  switch (o) {
    case GoalResult::Outcome::kPass:
      return "pass";
    case GoalResult::Outcome::kFail:
      return "fail";
    case GoalResult::Outcome::kNotChecked:
      break;
  }
  return "not_checked";
}

std::string log_name(const SuiteWorld& w, uint64_t seed) {
  return w.world.name + "-" + simulator_name(w.simulator) + "-seed" + std::to_string(seed) + ".log";
}

const ScoreSummary* find_score(const GroupSummary& g, const std::string& name) {
  for (const ScoreSummary& s : g.scores) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

}  // namespace

bool EvalResult::passed() const {
  if (!errors.empty()) return false;
  for (const GoalResult& g : goals) {
    if (g.outcome == GoalResult::Outcome::kFail) return false;
  }
  return true;
}

ScoreSummary summarise(const std::string& name, bool higher_is_worse,
                       const std::vector<double>& values, const std::vector<uint64_t>& seeds) {
  ScoreSummary s;
  s.name = name;
  s.higher_is_worse = higher_is_worse;
  if (values.empty()) {
    s.median = s.worst = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  size_t worst = 0;
  for (size_t i = 1; i < values.size(); ++i) {
    if (badness(values[i], higher_is_worse) > badness(values[worst], higher_is_worse)) worst = i;
  }
  s.worst = values[worst];
  s.worst_seed = seeds[worst];
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end(), [&](double a, double b) {
    return badness(a, higher_is_worse) < badness(b, higher_is_worse);
  });
  const size_t n = sorted.size();
  s.median = n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  return s;
}

std::vector<GoalResult> check_goals(const Suite& suite, const std::vector<GroupSummary>& groups) {
  std::vector<GoalResult> out;
  for (size_t w = 0; w < suite.worlds.size(); ++w) {
    std::vector<const GroupSummary*> mine;
    const GroupSummary* reference = nullptr;
    for (const GroupSummary& g : groups) {
      if (g.world != w) continue;
      mine.push_back(&g);
      if (g.noise_scale == 1.0) reference = &g;
    }
    for (const Goal& goal : suite.worlds[w].goals) {
      GoalResult base;
      base.world = w;
      base.goal = &goal;
      size_t checked = 0;
      for (const GroupSummary* g : mine) {
        if (goal.has_scale && g->noise_scale != goal.scale) continue;
        if (goal.bound == Goal::Bound::kMaxRatio && g->noise_scale == 1.0) continue;
        ++checked;
        GoalResult r = base;
        r.noise_scale = g->noise_scale;
        const ScoreSummary* s = find_score(*g, goal.score);
        if (g->runs == g->errors || s == nullptr) {
          r.outcome = GoalResult::Outcome::kFail;
          r.note = "no run of this world and scale succeeded";
          out.push_back(r);
          continue;
        }
        if (goal.stat == Goal::Stat::kWorst) r.seed = s->worst_seed;
        r.value = goal.stat == Goal::Stat::kWorst ? s->worst : s->median;
        r.limit = goal.value;
        if (goal.bound == Goal::Bound::kMaxRatio) {
          const ScoreSummary* ref = reference ? find_score(*reference, goal.score) : nullptr;
          if (ref == nullptr) {
            r.outcome = GoalResult::Outcome::kNotChecked;
            r.note = "needs noise scale x1 in the run";
            out.push_back(r);
            continue;
          }
          r.limit = goal.value * (goal.stat == Goal::Stat::kWorst ? ref->worst : ref->median);
        }
        // NaN on either side fails: a score that could not be measured meets no bound.
        const bool ok = goal.bound == Goal::Bound::kMin ? r.value >= r.limit : r.value <= r.limit;
        r.outcome = ok ? GoalResult::Outcome::kPass : GoalResult::Outcome::kFail;
        out.push_back(r);
      }
      if (checked == 0) {
        GoalResult r = base;
        r.noise_scale = goal.has_scale ? goal.scale : 1.0;
        r.note = goal.has_scale ? "that noise scale was not run"
                                : "needs a noise scale other than x1 in the run";
        out.push_back(r);
      }
    }
  }
  return out;
}

EvalResult evaluate(const Suite& suite, const EvalOptions& options) {
  EvalResult res;
  const size_t nw = suite.worlds.size();
  res.noise.resize(nw);
  std::vector<std::string> noise_error(nw);
  parallel_for(nw, options.threads, [&](size_t w) {
    const SuiteWorld& sw = suite.worlds[w];
    if (!true_noise(sw.simulator, sw.world, &res.noise[w], &noise_error[w])) {
      noise_error[w] = sw.label + ": " + noise_error[w];
    }
  });
  for (const std::string& e : noise_error) {
    if (!e.empty()) res.errors.push_back(e);
  }
  if (!options.log_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.log_dir, ec);
    if (ec) {
      res.errors.push_back("cannot create " + options.log_dir + ": " + ec.message());
      return res;
    }
  }

  for (size_t w = 0; w < nw; ++w) {
    for (uint64_t seed : suite.seeds) {
      for (double scale : suite.noise_scales) res.runs.push_back(RunRecord{w, seed, scale, {}});
    }
  }
  std::mutex progress_mutex;
  size_t done = 0;
  parallel_for(res.runs.size(), options.threads, [&](size_t i) {
    RunRecord& rec = res.runs[i];
    const SuiteWorld& sw = suite.worlds[rec.world];
    if (!noise_error[rec.world].empty()) {
      rec.result.error = "the world's sensor noise could not be measured";
    } else {
      RunSpec spec;
      spec.kind = sw.simulator;
      spec.world = &sw.world;
      spec.seed = rec.seed;
      spec.noise_scale = rec.noise_scale;
      spec.noise = res.noise[rec.world];
      spec.mode = suite.mode;
      spec.particles = suite.particles;
      spec.configure = options.configure;
      spec.make_filter = options.make_filter;
      // The inputs do not depend on the noise scale: one log per world and seed.
      if (!options.log_dir.empty() && rec.noise_scale == suite.noise_scales.front()) {
        spec.log_path = options.log_dir + "/" + log_name(sw, rec.seed);
      }
      try {
        rec.result = run_world(spec);
      } catch (const std::exception& e) {
        rec.result = RunResult{};
        rec.result.error = e.what();
      }
    }
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      options.progress(++done, res.runs.size());
    }
  });

  for (const RunRecord& rec : res.runs) {
    if (rec.result.ok) continue;
    char scale[32];
    std::snprintf(scale, sizeof(scale), "%g", rec.noise_scale);
    res.errors.push_back(suite.worlds[rec.world].label + " seed " + std::to_string(rec.seed) +
                         " noise x" + scale + ": " + rec.result.error);
  }
  for (size_t w = 0; w < nw; ++w) {
    for (double scale : suite.noise_scales) {
      GroupSummary g;
      g.world = w;
      g.noise_scale = scale;
      std::vector<const RunResult*> ok;
      std::vector<uint64_t> seeds;
      for (const RunRecord& rec : res.runs) {
        if (rec.world != w || rec.noise_scale != scale) continue;
        ++g.runs;
        if (!rec.result.ok) {
          ++g.errors;
          continue;
        }
        ok.push_back(&rec.result);
        seeds.push_back(rec.seed);
      }
      if (!ok.empty()) {
        for (size_t k = 0; k < ok.front()->scores.size(); ++k) {
          std::vector<double> values;
          for (const RunResult* r : ok) values.push_back(r->scores[k].value);
          const Score& first = ok.front()->scores[k];
          g.scores.push_back(summarise(first.name, first.higher_is_worse, values, seeds));
        }
      }
      res.groups.push_back(std::move(g));
    }
  }
  res.goals = check_goals(suite, res.groups);
  return res;
}

std::string text_report(const Suite& suite, const EvalResult& res) {
  std::string out;
  char line[512];
  auto add = [&](const char* text) { out += text; };
  std::snprintf(line, sizeof(line), "suite %s: %zu worlds, %zu seeds, %d particles, mode %s\n",
                suite.name.c_str(), suite.worlds.size(), suite.seeds.size(), suite.particles,
                pipeline::mode_name(suite.mode));
  add(line);
  for (size_t w = 0; w < suite.worlds.size(); ++w) {
    const SuiteWorld& sw = suite.worlds[w];
    const SensorNoise& n = res.noise[w];
    const std::string source = n.samples > 0 ? "measured on " + std::to_string(n.samples) +
                                                   " extracted poles, seed " +
                                                   std::to_string(kNoiseMeasurementSeed)
                                             : std::string("world file");
    std::snprintf(line, sizeof(line),
                  "\n== %s (%s): %zu poles; true noise range %.4g m, bearing %.4g rad (%s)\n",
                  sw.label.c_str(), sw.file.c_str(), sw.world.poles.size(), n.sigma_range_m,
                  n.sigma_bearing_rad, source.c_str());
    add(line);
    std::vector<const GroupSummary*> groups;
    for (const GroupSummary& g : res.groups) {
      if (g.world == w) groups.push_back(&g);
    }
    std::snprintf(line, sizeof(line), "%-24s", "score");
    add(line);
    for (const GroupSummary* g : groups) {
      std::snprintf(line, sizeof(line), " | x%-5g %9s %9s %5s", g->noise_scale, "median", "worst",
                    "seed");
      add(line);
    }
    add("\n");
    const GroupSummary* any = nullptr;
    for (const GroupSummary* g : groups) {
      if (!g->scores.empty()) any = g;
    }
    const size_t rows = any ? any->scores.size() : 0;
    for (size_t k = 0; k < rows; ++k) {
      std::snprintf(line, sizeof(line), "%-24s", any->scores[k].name.c_str());
      add(line);
      for (const GroupSummary* g : groups) {
        if (g->scores.empty()) {
          std::snprintf(line, sizeof(line), " | %-6s %9s %9s %5s", "", "-", "-", "-");
        } else {
          const ScoreSummary& s = g->scores[k];
          std::snprintf(line, sizeof(line), " | %-6s %9s %9s %5llu", "", fmt(s.median).c_str(),
                        fmt(s.worst).c_str(), static_cast<unsigned long long>(s.worst_seed));
        }
        add(line);
      }
      add("\n");
    }
    for (const GroupSummary* g : groups) {
      if (g->errors > 0) {
        std::snprintf(line, sizeof(line), "x%g: %d of %d runs failed (see errors below)\n",
                      g->noise_scale, g->errors, g->runs);
        add(line);
      }
    }
  }
  int pass = 0, fail = 0, unchecked = 0;
  add("\ngoals (the statistic over seeds, per noise scale):\n");
  for (const GoalResult& g : res.goals) {
    const char* tag = "NOT CHECKED";
    if (g.outcome == GoalResult::Outcome::kPass) {
      tag = "PASS";
      ++pass;
    } else if (g.outcome == GoalResult::Outcome::kFail) {
      tag = "FAIL";
      ++fail;
    } else {
      ++unchecked;
    }
    std::string detail;
    if (!g.note.empty()) {
      detail = g.note;
    } else {
      detail = fmt(g.value) + " vs " + fmt(g.limit);
      if (g.goal->stat == Goal::Stat::kWorst) detail += " (seed " + std::to_string(g.seed) + ")";
    }
    std::snprintf(line, sizeof(line), "  %-11s %-28s x%-4g %s: %s\n", tag,
                  suite.worlds[g.world].label.c_str(), g.noise_scale, g.goal->describe().c_str(),
                  detail.c_str());
    add(line);
  }
  if (!res.errors.empty()) {
    add("\nerrors:\n");
    for (const std::string& e : res.errors) {
      out += "  " + e + "\n";
    }
  }
  double step_us = 0.0;
  int64_t ok_runs = 0;
  for (const RunRecord& r : res.runs) {
    if (!r.result.ok) continue;
    step_us += r.result.mean_step_us;
    ++ok_runs;
  }
  std::snprintf(line, sizeof(line),
                "\n%zu runs (%zu failed), mean %.0f us per filter step; goals: %d passed, %d "
                "failed, %d not checked: %s\n",
                res.runs.size(), res.runs.size() - static_cast<size_t>(ok_runs),
                ok_runs > 0 ? step_us / static_cast<double>(ok_runs) : 0.0, pass, fail, unchecked,
                res.passed() ? "PASS" : "FAIL");
  add(line);
  return out;
}

nlohmann::json json_report(const Suite& suite, const EvalResult& res) {
  nlohmann::json j;
  j["suite"] = suite.name;
  j["seeds"] = suite.seeds;
  j["particles"] = suite.particles;
  j["mode"] = pipeline::mode_name(suite.mode);
  j["noise_scales"] = suite.noise_scales;
  nlohmann::json worlds = nlohmann::json::array();
  for (size_t w = 0; w < suite.worlds.size(); ++w) {
    const SuiteWorld& sw = suite.worlds[w];
    worlds.push_back({{"label", sw.label},
                      {"world", sw.world.name},
                      {"simulator", simulator_name(sw.simulator)},
                      {"file", sw.file},
                      {"poles", sw.world.poles.size()},
                      {"true_sigma_range_m", num(res.noise[w].sigma_range_m)},
                      {"true_sigma_bearing_rad", num(res.noise[w].sigma_bearing_rad)},
                      {"noise_samples", res.noise[w].samples}});
  }
  j["worlds"] = worlds;
  nlohmann::json runs = nlohmann::json::array();
  for (const RunRecord& r : res.runs) {
    nlohmann::json scores = nlohmann::json::object();
    for (const Score& s : r.result.scores) scores[s.name] = num(s.value);
    runs.push_back({{"world", suite.worlds[r.world].label},
                    {"seed", r.seed},
                    {"noise_scale", r.noise_scale},
                    {"ok", r.result.ok},
                    {"error", r.result.error},
                    {"sigma_range_m", r.result.sigma_range_m},
                    {"sigma_bearing_rad", r.result.sigma_bearing_rad},
                    {"mean_step_us", r.result.mean_step_us},
                    {"scores", scores}});
  }
  j["runs"] = runs;
  nlohmann::json summary = nlohmann::json::array();
  for (const GroupSummary& g : res.groups) {
    nlohmann::json scores = nlohmann::json::object();
    for (const ScoreSummary& s : g.scores) {
      scores[s.name] = {
          {"median", num(s.median)}, {"worst", num(s.worst)}, {"worst_seed", s.worst_seed}};
    }
    summary.push_back({{"world", suite.worlds[g.world].label},
                       {"noise_scale", g.noise_scale},
                       {"runs", g.runs},
                       {"errors", g.errors},
                       {"scores", scores}});
  }
  j["summary"] = summary;
  nlohmann::json goals = nlohmann::json::array();
  for (const GoalResult& g : res.goals) {
    goals.push_back({{"world", suite.worlds[g.world].label},
                     {"goal", g.goal->describe()},
                     {"score", g.goal->score},
                     {"noise_scale", g.noise_scale},
                     {"outcome", outcome_name(g.outcome)},
                     {"value", num(g.value)},
                     {"limit", num(g.limit)},
                     {"seed", g.seed},
                     {"note", g.note}});
  }
  j["goals"] = goals;
  j["errors"] = res.errors;
  j["passed"] = res.passed();
  return j;
}

}  // namespace poleslam::suite
