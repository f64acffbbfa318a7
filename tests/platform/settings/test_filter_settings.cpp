// Filter settings from text: --param items and YAML files, every row, every error with its place.
#include <doctest/doctest.h>

#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "estimator/config_table.hpp"
#include "setting_samples.hpp"
#include "settings/filter_settings.hpp"
#include "test_support.hpp"

using namespace poleslam;
namespace est = poleslam::estimator;

namespace {

std::vector<const est::Setting*> rows() {
  std::vector<const est::Setting*> out;
  for (const est::Setting* s = est::settings_begin(); s != est::settings_end(); ++s)
    out.push_back(s);
  return out;
}

/// A temporary file that removes itself.
struct TempFile {
  std::string path;
  explicit TempFile(const std::string& text) {
    char name[] = "/tmp/poleslam_settings_XXXXXX";
    const int fd = mkstemp(name);
    REQUIRE(fd >= 0);
    ::close(fd);
    path = name;
    std::ofstream(path) << text;
  }
  ~TempFile() { std::remove(path.c_str()); }
};

/// Every row at its non-default value, and each row checked against it.
est::FilterConfig all_non_default() {
  est::FilterConfig c;
  for (const est::Setting* s : rows()) s->set(&c, test::non_default_value(*s));
  return c;
}

void check_all_non_default(const est::FilterConfig& c) {
  for (const est::Setting* s : rows()) {
    INFO(std::string(s->name));
    CHECK(test::same_value(*s, s->get(c), test::non_default_value(*s)));
  }
}

/// Reads `text` as a YAML file; expects an error, returns it (*path: the file's name).
std::string yaml_error(const std::string& text, std::string* path = nullptr) {
  TempFile f(text);
  if (path) *path = f.path;
  est::FilterConfig c;
  std::string err;
  CHECK_FALSE(settings::apply_yaml_file(f.path, &c, &err));
  return err;
}

}  // namespace

TEST_CASE("--param: every setting round-trips, one non-default value per row") {
  std::vector<std::string> items;
  for (const est::Setting* s : rows()) {
    items.push_back(std::string(s->name) + "=" +
                    test::setting_text(*s, test::non_default_value(*s)));
  }
  est::FilterConfig c;
  std::string err;
  REQUIRE_MESSAGE(settings::apply_param_items(items, &c, &err), err);
  check_all_non_default(c);
}

TEST_CASE("--param: malformed items, misspelled names and bad values name the option") {
  est::FilterConfig c;
  std::string err;
  CHECK_FALSE(settings::apply_param_items({"sigma_range_m"}, &c, &err));
  CHECK(err.find("--param 'sigma_range_m': expected NAME=VALUE") == 0);
  CHECK_FALSE(settings::apply_param_items({"=3"}, &c, &err));
  CHECK_FALSE(settings::apply_param_items({"track_m=0.5"}, &c, &err));
  CHECK(err.find("--param 'track_m=0.5': unknown setting 'track_m'") == 0);
  CHECK(err.find("did you mean 'track_width_m'") != std::string::npos);
  CHECK_FALSE(settings::apply_param_items({"sigma_bearing_rad=nan"}, &c, &err));
  CHECK(err.find("not a finite number") != std::string::npos);
  CHECK_FALSE(settings::apply_param_items({"sigma_bearing_rad=-1"}, &c, &err));
  CHECK(err.find("(0, +inf)") != std::string::npos);
  CHECK(c.sensor.sigma_bearing_rad == est::FilterConfig{}.sensor.sigma_bearing_rad);
  // Later items win.
  REQUIRE(settings::apply_param_items({"particles=10", "particles=20"}, &c, &err));
  CHECK(c.particles == 20);
}

TEST_CASE("YAML: every setting round-trips through a filter: mapping") {
  std::string text = "# one value per row, none the default\nfilter:\n";
  for (const est::Setting* s : rows()) {
    text += "  " + std::string(s->name) + ": " +
            test::setting_text(*s, test::non_default_value(*s)) + "\n";
  }
  TempFile f(text);
  est::FilterConfig c;
  std::string err;
  REQUIRE_MESSAGE(settings::apply_yaml_file(f.path, &c, &err), err);
  check_all_non_default(c);
}

TEST_CASE("YAML: poleslam config --yaml output reads back to the same configuration") {
  const est::FilterConfig configs[] = {est::FilterConfig{}, all_non_default()};
  for (int k = 0; k < 2; ++k) {
    const est::FilterConfig& want = configs[k];
    TempFile f(settings::to_yaml(want));
    est::FilterConfig c = configs[1 - k];  // every value must come from the file
    std::string err;
    REQUIRE_MESSAGE(settings::apply_yaml_file(f.path, &c, &err), err);
    for (const est::Setting* s : rows()) {
      INFO(std::string(s->name));
      CHECK(test::same_value(*s, s->get(c), s->get(want)));
    }
  }
}

TEST_CASE("YAML: a misspelled name fails with file, line, column and the nearest name") {
  std::string path;
  std::string err = yaml_error("filter:\n  particles: 100\n  track_m: 0.5\n", &path);
  CHECK(err.find(path + ":3:3: unknown setting 'track_m'") == 0);
  CHECK(err.find("did you mean 'track_width_m'") != std::string::npos);
  // Older documents wrote sensor.sigma_range_m.
  err = yaml_error("filter:\n  sensor.sigma_range_m: 0.02\n");
  CHECK(err.find("did you mean 'sigma_range_m'") != std::string::npos);
}

TEST_CASE("YAML: bad values, duplicates, wrong shapes and syntax errors are named") {
  std::string path;
  std::string err = yaml_error("filter:\n  sigma_range_m: .nan\n", &path);
  CHECK(err.find(path + ":2:18: sigma_range_m: '.nan' is not a number") == 0);
  err = yaml_error("filter:\n  sigma_range_m: nan\n");
  CHECK(err.find("not a finite number") != std::string::npos);
  err = yaml_error("filter:\n  resample_neff_ratio: 2\n");
  CHECK(err.find("[0, 1]") != std::string::npos);
  err = yaml_error("filter:\n  particles: 10\n  particles: 20\n", &path);
  CHECK(err.find(path + ":3:3: particles: set twice (first at line 2)") == 0);
  err = yaml_error("filter:\n  particles: [1, 2]\n");
  CHECK(err.find("particles: expected a single value") != std::string::npos);
  err = yaml_error("filter:\n  particles:\n");
  CHECK(err.find("particles: no value") != std::string::npos);
  err = yaml_error("filter: [particles]\n");
  CHECK(err.find("expected a mapping") != std::string::npos);
  err = yaml_error("filtre:\n  particles: 10\n", &path);
  CHECK(err.find(path + ":1:1: unknown section 'filtre'") == 0);
  err = yaml_error("particles: 10\n");
  CHECK(err.find("unknown section 'particles'") != std::string::npos);
  err = yaml_error("# nothing\n");
  CHECK(err.find("expected a mapping") != std::string::npos);
  err = yaml_error("filter:\n  particles: 10\n   seed: [\n", &path);
  CHECK(err.find(path + ":") == 0);
  est::FilterConfig c;
  CHECK_FALSE(settings::apply_yaml_file("/nonexistent/x.yaml", &c, &err));
  CHECK(err.find("/nonexistent/x.yaml: cannot open") == 0);
}

TEST_CASE("YAML: a file with an error changes nothing; the daemon's own sections are allowed") {
  TempFile f("filter:\n  particles: 77\n  seed: -1\n");
  est::FilterConfig c;
  std::string err;
  CHECK_FALSE(settings::apply_yaml_file(f.path, &c, &err));
  CHECK(c.particles == est::FilterConfig{}.particles);
  TempFile d("lidar:\n  port: /dev/ttyS0\nfilter:\n  particles: 77\n");
  CHECK_FALSE(settings::apply_yaml_file(d.path, &c, &err));
  REQUIRE_MESSAGE(settings::apply_yaml_file(d.path, &c, &err, {"lidar"}), err);
  CHECK(c.particles == 77);
}

TEST_CASE("docs/config.md is the table's markdown (regenerate: poleslam config --markdown)") {
  const std::string path = test::data_path("../../docs/config.md");
  std::ifstream in(path);
  REQUIRE_MESSAGE(in.good(), "missing " << path);
  std::stringstream committed;
  committed << in.rdbuf();
  const std::string generated = settings::markdown();
  CHECK_MESSAGE(committed.str() == generated,
                "docs/config.md differs from the settings table: run build/bin/poleslam config "
                "--markdown > docs/config.md");
  // Every setting is documented with its default.
  for (const est::Setting* s : rows()) {
    CHECK(generated.find("| `" + std::string(s->name) + "` | `" +
                         settings::value_text(*s, est::FilterConfig{}) + "` |") !=
          std::string::npos);
  }
}
