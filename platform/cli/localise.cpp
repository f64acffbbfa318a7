#include "localise.hpp"

#include <cstdio>
#include <vector>

#include "backend_factory.hpp"
#include "estimator/localizer.hpp"
#include "mapio/map_file.hpp"

namespace poleslam::cli {

void LocaliseOptions::add_to(CLI::App* app) {
  app->add_option("--localise-map", map_file,
                  "localise on this saved map (docs/map_format.md) instead of SLAM");
  app->add_flag("--global", global,
                "with --localise-map: unknown start (global localisation over the map's box)");
  app->add_option("--save-map", save_map, "write the map at the end of the run (map file)");
}

bool LocaliseOptions::check(std::string* error) const {
  if (global && !localising()) {
    *error = "--global needs --localise-map";
    return false;
  }
  return true;
}

std::unique_ptr<estimator::Filter> make_localizer(const LocaliseOptions& o,
                                                  const std::string& backend,
                                                  estimator::FilterConfig cfg, std::string* error) {
  if (!o.localising()) return nullptr;
  mapio::PoleMap map;
  if (mapio::load_map_file(o.map_file, &map, error) != mapio::LoadStatus::kOk) return nullptr;
  if (map.poles.empty()) {
    *error = o.map_file + ": the map has no poles to localise on";
    return nullptr;
  }
  if (static_cast<int64_t>(map.poles.size()) > cfg.localisation.map_capacity) {
    *error = o.map_file + ": " + std::to_string(map.poles.size()) +
             " poles, more than loc_map_capacity " + std::to_string(cfg.localisation.map_capacity);
    return nullptr;
  }
  if (o.global) cfg.localisation.global_start = true;
  const std::vector<estimator::SiteLandmark> poles = mapio::site_landmarks(map);
  std::unique_ptr<estimator::Localizer> loc = bench::start_localizer(backend, cfg, poles, error);
  if (!loc) *error = o.map_file + ": " + *error;
  return loc;
}

std::unique_ptr<estimator::Filter> make_run_filter(const LocaliseOptions& o,
                                                   const std::string& backend,
                                                   const estimator::FilterConfig& cfg,
                                                   std::unique_ptr<estimator::Filter> slam,
                                                   std::string* error) {
  if (o.localising()) return make_localizer(o, backend, cfg, error);
  std::unique_ptr<estimator::Filter> f =
      slam ? std::move(slam) : bench::make_filter(backend, error);
  if (!f) return nullptr;
  const estimator::Status st = f->init(cfg);
  if (st != estimator::Status::kOk) {
    *error = bench::init_failure(*f, st);
    return nullptr;
  }
  return f;
}

void report_localisation(const estimator::Filter& filter, RunReport* report) {
  const auto* loc = dynamic_cast<const estimator::Localizer*>(&filter);
  if (loc == nullptr) return;
  const estimator::LocalizerState& s = loc->state();
  const estimator::LocalizerStats& k = loc->localizer_stats();
  const bool done = s.ever_converged;
  const double t_s =
      done ? static_cast<double>(s.converged_stamp_us - s.start_stamp_us) * 1e-6 : 0.0;
  report->json["mode"] = s.global ? "localisation-global" : "localisation";
  report->json["localisation"] = {
      {"global", s.global},
      {"converged", s.converged},
      {"ever_converged", done},
      {"time_to_converge_s", done ? nlohmann::json(t_s) : nlohmann::json(nullptr)},
      {"updates_to_converge", done ? nlohmann::json(s.updates_to_converge) : nullptr},
      {"map_poles", s.map_poles},
      {"grid_cell_m", loc->grid_cell_m()},
      {"observations", k.observations},
      {"matched_observations", k.matched_observations},
      {"outlier_observations", k.outlier_observations},
      {"rejected_maps", k.rejected_maps},
      {"restarts", k.restarts},
      {"relocalisations", k.relocalisations}};
  std::printf(
      "localisation%s on %d poles: %s (converged %s), %llu observations, %llu matched, %llu "
      "outliers\n",
      s.global ? " (global start)" : "", s.map_poles, s.converged ? "converged" : "not converged",
      done ? (std::to_string(t_s) + " s after the start").c_str() : "never",
      static_cast<unsigned long long>(k.observations),
      static_cast<unsigned long long>(k.matched_observations),
      static_cast<unsigned long long>(k.outlier_observations));
}

bool save_map_if_asked(const LocaliseOptions& o, const estimator::Filter& filter,
                       std::string* error) {
  if (o.save_map.empty()) return true;
  const bool loc = dynamic_cast<const estimator::Localizer*>(&filter) != nullptr;
  return mapio::save_map_file(o.save_map,
                              mapio::map_from_filter(filter, loc ? "localisation" : "slam"), error);
}

}  // namespace poleslam::cli
