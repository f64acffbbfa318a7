// The daemon's YAML configuration (docs/daemon.md). Every key is checked here, before any
// device is touched; errors name file:line:column and the dotted key.
#include "daemon/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>

#include "settings/filter_settings.hpp"

namespace poleslam::daemon {
namespace {

namespace ce = poleslam::drivers::can_encoder;
namespace cg = poleslam::drivers::can_gyro;
namespace pm = poleslam::platform::modbus;

// Thrown inside this file only; load_config turns it into *error.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  std::string where(const YAML::Node& n) const {
    const YAML::Mark m = n.Mark();
    if (m.is_null()) return file_;
    return file_ + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& key, const std::string& what) {
    throw ConfigError(where(n) + ": " + key + ": " + what);
  }

  /// The mapping at `key` of `parent` (a null node, not a map, when absent); unknown keys are
  /// errors.
  YAML::Node section(const YAML::Node& parent, const std::string& key, const std::string& dotted,
                     std::initializer_list<const char*> allowed) {
    const YAML::Node n = parent[key];
    if (!n || n.IsNull()) return YAML::Node();
    if (!n.IsMap()) fail(n, dotted, "expected a mapping");
    check_keys(n, dotted, allowed);
    return n;
  }
  void check_keys(const YAML::Node& map, const std::string& dotted,
                  std::initializer_list<const char*> allowed) {
    for (const auto& kv : map) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      bool ok = false;
      for (const char* a : allowed) ok = ok || k == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(kv.first, join(dotted, k), "unknown key (expected one of: " + list + ")");
      }
    }
  }
  static std::string join(const std::string& a, const std::string& b) {
    return a.empty() ? b : a + "." + b;
  }

  bool scalar(const YAML::Node& sec, const char* key, const std::string& dotted, std::string* out) {
    if (!sec) return false;
    const YAML::Node n = sec[key];
    if (!n) return false;
    if (!n.IsScalar()) fail(n, join(dotted, key), "expected a value");
    *out = n.Scalar();
    last_ = n;
    return true;
  }
  void text(const YAML::Node& sec, const char* key, const std::string& dotted, std::string* out) {
    std::string v;
    if (!scalar(sec, key, dotted, &v)) return;
    if (v.empty()) fail(last_, join(dotted, key), "must not be empty");
    *out = v;
  }
  void number(const YAML::Node& sec, const char* key, const std::string& dotted, double lo,
              double hi, double* out) {
    std::string v;
    if (!scalar(sec, key, dotted, &v)) return;
    char* end = nullptr;
    errno = 0;
    const double d = std::strtod(v.c_str(), &end);
    if (v.empty() || end == nullptr || *end != '\0' || errno != 0 || !std::isfinite(d) || d < lo ||
        d > hi) {
      std::ostringstream r;
      r << "expected a number in [" << lo << ", " << hi << "], got '" << v << "'";
      fail(last_, join(dotted, key), r.str());
    }
    *out = d;
  }
  template <typename T>
  void integer(const YAML::Node& sec, const char* key, const std::string& dotted, long long lo,
               long long hi, T* out) {
    std::string v;
    if (!scalar(sec, key, dotted, &v)) return;
    char* end = nullptr;
    errno = 0;
    const long long x = std::strtoll(v.c_str(), &end, 0);
    if (v.empty() || *end != '\0' || errno != 0 || x < lo || x > hi) {
      fail(last_, join(dotted, key),
           "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
               "], got '" + v + "'");
    }
    *out = static_cast<T>(x);
  }
  void boolean(const YAML::Node& sec, const char* key, const std::string& dotted, bool* out) {
    std::string v;
    if (!scalar(sec, key, dotted, &v)) return;
    if (v == "true" || v == "yes" || v == "on") {
      *out = true;
    } else if (v == "false" || v == "no" || v == "off") {
      *out = false;
    } else {
      fail(last_, join(dotted, key), "expected true or false, got '" + v + "'");
    }
  }
  /// Seconds as microseconds (uint32).
  void micros(const YAML::Node& sec, const char* key, const std::string& dotted, double lo_s,
              double hi_s, uint32_t* out_us) {
    double s = static_cast<double>(*out_us) * 1e-6;
    number(sec, key, dotted, lo_s, hi_s, &s);
    *out_us = static_cast<uint32_t>(std::llround(s * 1e6));
  }
  /// One of `words`; @return its index (or `current` when the key is absent).
  int choice(const YAML::Node& sec, const char* key, const std::string& dotted,
             std::initializer_list<const char*> words, int current) {
    std::string v;
    if (!scalar(sec, key, dotted, &v)) return current;
    int i = 0;
    std::string list;
    for (const char* w : words) {
      if (v == w) return i;
      list += std::string(list.empty() ? "" : ", ") + w;
      ++i;
    }
    fail(last_, join(dotted, key), "'" + v + "' is not one of: " + list);
  }
  /// Where the last scalar read was (for checks that involve several keys).
  const YAML::Node& last() const { return last_; }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  YAML::Node last_;
};

void read_wheel(Reader& r, const YAML::Node& enc, const char* side, ce::WheelConfig* w) {
  const std::string dotted = std::string("encoders.") + side;
  const YAML::Node s =
      r.section(enc, side, dotted,
                {"node_id", "counts_per_rev", "gear_ratio", "direction", "position_bits",
                 "position_offset", "sequence_byte", "tpdo_cob_id"});
  if (!s.IsMap()) return;
  r.integer(s, "node_id", dotted, 1, 127, &w->node_id);
  r.number(s, "counts_per_rev", dotted, 1.0, 1e9, &w->counts_per_rev);
  r.number(s, "gear_ratio", dotted, 1e-6, 1e6, &w->gear_ratio);
  int dir = w->direction;
  r.integer(s, "direction", dotted, -1, 1, &dir);
  if (dir == 0) r.fail(r.last(), dotted + ".direction", "expected 1 or -1, got '0'");
  w->direction = static_cast<int8_t>(dir);
  r.integer(s, "position_bits", dotted, 16, 32, &w->position_bits);
  if (w->position_bits != 16 && w->position_bits != 24 && w->position_bits != 32) {
    r.fail(r.last(), dotted + ".position_bits", "expected 16, 24 or 32");
  }
  r.integer(s, "position_offset", dotted, 0, 7, &w->position_offset);
  r.integer(s, "sequence_byte", dotted, -1, 7, &w->sequence_byte);
  r.integer(s, "tpdo_cob_id", dotted, 0, 0x7FF, &w->tpdo_cob_id);
}

void read_gyro(Reader& r, const YAML::Node& root, const EncoderSettings& enc, GyroSettings* g) {
  if (!root["gyro"]) return;
  if (root["gyro"].IsNull()) {
    // A bare `gyro:` would otherwise mean no gyro, silently, beside a filter.gyro_turn that
    // then says the section is missing.
    r.fail(root["gyro"], "gyro",
           "an empty section: give the gyro's settings, or `gyro: {}` for all defaults, or "
           "remove the key");
  }
  const YAML::Node s =
      r.section(root, "gyro", "gyro",
                {"cob_id", "rate_offset", "rate_bits", "rate_lsb_radps", "direction",
                 "sequence_byte", "expected_period_s", "stale_timeout_s", "max_rate_radps",
                 "node_id", "heartbeat_timeout_s", "latency_s"});
  if (!s.IsMap()) return;
  g->enabled = true;
  cg::Config& d = g->decoder;
  r.integer(s, "cob_id", "gyro", 1, 0x7FF, &d.cob_id);
  r.integer(s, "rate_offset", "gyro", 0, 7, &d.rate_offset);
  r.integer(s, "rate_bits", "gyro", 16, 32, &d.rate_bits);
  if (d.rate_bits != 16 && d.rate_bits != 32)
    r.fail(r.last(), "gyro.rate_bits", "expected 16 or 32");
  r.number(s, "rate_lsb_radps", "gyro", 1e-12, 1.0, &d.rate_lsb_radps);
  int dir = d.direction;
  r.integer(s, "direction", "gyro", -1, 1, &dir);
  if (dir == 0) r.fail(r.last(), "gyro.direction", "expected 1 or -1, got '0'");
  d.direction = static_cast<int8_t>(dir);
  r.integer(s, "sequence_byte", "gyro", -1, 7, &d.sequence_byte);
  r.micros(s, "expected_period_s", "gyro", 0.0, 10.0, &d.expected_period_us);
  // 0 turns the check off; anything else below 1 ms would round to it (or trip every frame).
  double stale_s = static_cast<double>(d.stale_timeout_us) * 1e-6;
  r.number(s, "stale_timeout_s", "gyro", 0.0, 60.0, &stale_s);
  if (stale_s != 0.0 && stale_s < 0.001) {
    r.fail(s["stale_timeout_s"], "gyro.stale_timeout_s", "expected 0 (off) or at least 0.001 s");
  }
  d.stale_timeout_us = static_cast<uint32_t>(std::llround(stale_s * 1e6));
  // The runtime refuses a rate above 100 rad/s as implausible: a larger bound would pass readings
  // the decoder calls good and the filter then drops.
  r.number(s, "max_rate_radps", "gyro", 0.01, 100.0, &d.max_rate_radps);
  r.integer(s, "node_id", "gyro", 0, 127, &d.node_id);
  r.micros(s, "heartbeat_timeout_s", "gyro", 0.0, 60.0, &d.heartbeat_timeout_us);
  r.micros(s, "latency_s", "gyro", 0.0, cg::kMaxLatencyUs * 1e-6, &d.latency_us);
  const char* why = nullptr;
  if (cg::GyroDecoder::validate(d, &why) != hal::Status::kOk) {
    r.fail(s, "gyro", std::string("invalid: ") + (why != nullptr ? why : "?"));
  }
  // One bus: the gyro's frames must not be taken for the drives' (or the other way round).
  const ce::Config& e = enc.adapter.decoder;
  const auto hex = [](uint32_t id) {
    char b[16];
    std::snprintf(b, sizeof(b), "0x%03X", static_cast<unsigned>(id));
    return std::string(b);
  };
  for (const ce::WheelConfig* w : {&e.left, &e.right}) {
    const uint32_t tpdo = w->tpdo_cob_id != 0 ? w->tpdo_cob_id : 0x180u + w->node_id;
    const uint32_t heartbeat = 0x700u + w->node_id;
    if (d.cob_id == tpdo) {
      r.fail(s, "gyro.cob_id", "the id of a wheel drive's TPDO (" + hex(tpdo) + ")");
    }
    if (d.cob_id == heartbeat) {
      r.fail(s, "gyro.cob_id", "the id of a wheel drive's heartbeat (" + hex(heartbeat) + ")");
    }
    if (d.node_id != 0 && d.node_id == w->node_id) {
      r.fail(s, "gyro.node_id", "the node id of a wheel drive");
    }
    if (d.node_id != 0 && 0x700u + static_cast<uint32_t>(d.node_id) == tpdo) {
      r.fail(s, "gyro.node_id",
             "its heartbeat id (" + hex(0x700u + d.node_id) + ") is a wheel drive's TPDO id");
    }
  }
  if (d.cob_id == 0x080) r.fail(s, "gyro.cob_id", "the SYNC id (0x80)");
}

void read_lidar(Reader& r, const YAML::Node& root, LidarSettings* l) {
  const YAML::Node s =
      r.section(root, "lidar", "lidar",
                {"protocol", "device", "baud", "target_baud", "host", "port", "login",
                 "rssi_reflective_threshold", "reply_timeout_s", "watchdog_s", "noisy_watchdog_s",
                 "backoff_initial_s", "backoff_max_s"});
  if (!s.IsMap()) throw ConfigError(r.file() + ": lidar: missing section (the scanner)");
  std::string proto;
  if (!r.scalar(s, "protocol", "lidar", &proto)) {
    r.fail(s, "lidar.protocol", "missing (lms2xx, cola-a or cola-b)");
  }
  l->protocol = static_cast<LidarProtocol>(
      r.choice(s, "protocol", "lidar", {"lms2xx", "cola-a", "cola-b"}, 0));
  if (l->protocol == LidarProtocol::kLms2xx) {
    r.text(s, "device", "lidar", &l->device);
    if (l->device.empty()) r.fail(s, "lidar.device", "missing (the serial device of the LMS2xx)");
    r.integer(s, "baud", "lidar", 9600, 500000, &l->baud);
    r.integer(s, "target_baud", "lidar", 0, 500000, &l->target_baud);
    for (uint32_t b : {l->baud, l->target_baud}) {
      if (b != 0 && b != 9600 && b != 19200 && b != 38400 && b != 500000) {
        r.fail(r.last(), "lidar.baud", "expected 9600, 19200, 38400 or 500000");
      }
    }
    if (s["host"] || s["port"]) r.fail(s, "lidar.host", "only for cola-a / cola-b");
  } else {
    r.text(s, "host", "lidar", &l->host);
    if (l->host.empty()) r.fail(s, "lidar.host", "missing (the scanner's address)");
    r.integer(s, "port", "lidar", 1, 65535, &l->port);
    r.boolean(s, "login", "lidar", &l->login);
    r.integer(s, "rssi_reflective_threshold", "lidar", 1, 65535, &l->rssi_reflective_threshold);
    if (l->rssi_reflective_threshold == 0) {
      r.fail(s, "lidar.rssi_reflective_threshold",
             "missing (RSSI at or above which a beam hit a reflector)");
    }
    if (s["device"]) r.fail(s, "lidar.device", "only for lms2xx");
  }
  r.micros(s, "reply_timeout_s", "lidar", 0.001, 60.0, &l->timing.reply_timeout_us);
  r.micros(s, "watchdog_s", "lidar", 0.001, 60.0, &l->timing.watchdog_us);
  r.micros(s, "noisy_watchdog_s", "lidar", 0.001, 600.0, &l->timing.noisy_watchdog_us);
  if (l->timing.noisy_watchdog_us < l->timing.watchdog_us) {
    // Unset, the noisy-line limit follows a longer watchdog; set, it must not be shorter.
    if (s["noisy_watchdog_s"]) {
      r.fail(s["noisy_watchdog_s"], "lidar.noisy_watchdog_s", "must be >= lidar.watchdog_s");
    }
    l->timing.noisy_watchdog_us = l->timing.watchdog_us;
  }
  r.micros(s, "backoff_initial_s", "lidar", 0.001, 60.0, &l->timing.backoff_initial_us);
  r.micros(s, "backoff_max_s", "lidar", 0.001, 600.0, &l->timing.backoff_max_us);
}

void read_encoders(Reader& r, const YAML::Node& root, EncoderSettings* e) {
  const YAML::Node s =
      r.section(root, "encoders", "encoders",
                {"transport", "interface", "bind_address", "bind_port", "peer_address", "peer_port",
                 "left", "right", "pairing", "sync_has_counter", "sync_counter_overflow",
                 "produce_sync_period_s", "expected_period_s", "stale_timeout_s",
                 "heartbeat_timeout_s", "max_wheel_speed_radps", "jump_slack_rad"});
  if (!s.IsMap()) throw ConfigError(r.file() + ": encoders: missing section (the wheel encoders)");
  std::string t;
  if (!r.scalar(s, "transport", "encoders", &t)) {
    r.fail(s, "encoders.transport", "missing (socketcan or udp)");
  }
  e->transport =
      static_cast<CanTransport>(r.choice(s, "transport", "encoders", {"socketcan", "udp"}, 0));
  if (e->transport == CanTransport::kSocketCan) {
    r.text(s, "interface", "encoders", &e->interface);
  } else {
    r.text(s, "bind_address", "encoders", &e->bind_address);
    r.integer(s, "bind_port", "encoders", 0, 65535, &e->bind_port);
    r.text(s, "peer_address", "encoders", &e->peer_address);
    r.integer(s, "peer_port", "encoders", 1, 65535, &e->peer_port);
    if (e->peer_port == 0) r.fail(s, "encoders.peer_port", "missing (the emulator's UDP port)");
  }
  ce::Config& d = e->adapter.decoder;
  d.right.node_id = 2;
  read_wheel(r, s, "left", &d.left);
  read_wheel(r, s, "right", &d.right);
  if (d.left.node_id == d.right.node_id) {
    r.fail(s, "encoders.right.node_id", "the same node id as encoders.left.node_id");
  }
  d.pairing = r.choice(s, "pairing", "encoders", {"sync", "free_running"}, 0) == 0
                  ? ce::Pairing::kSync
                  : ce::Pairing::kFreeRunning;
  r.boolean(s, "sync_has_counter", "encoders", &d.sync_has_counter);
  r.integer(s, "sync_counter_overflow", "encoders", 2, 240, &d.sync_counter_overflow);
  r.micros(s, "produce_sync_period_s", "encoders", 0.0, 10.0, &e->adapter.produce_sync_period_us);
  r.micros(s, "expected_period_s", "encoders", 0.0, 10.0, &d.expected_period_us);
  r.micros(s, "stale_timeout_s", "encoders", 0.001, 60.0, &d.stale_timeout_us);
  r.micros(s, "heartbeat_timeout_s", "encoders", 0.0, 60.0, &d.heartbeat_timeout_us);
  r.number(s, "max_wheel_speed_radps", "encoders", 0.1, 1e4, &d.max_wheel_speed_radps);
  r.number(s, "jump_slack_rad", "encoders", 0.0, 100.0, &d.jump_slack_rad);
  const char* why = nullptr;
  if (ce::EncoderDecoder::validate(d, &why) != hal::Status::kOk) {
    r.fail(s, "encoders", std::string("invalid: ") + (why != nullptr ? why : "?"));
  }
}

// robot: geometry and mount, the filter settings of those names (one name, one meaning).
void read_robot(Reader& r, const YAML::Node& root, estimator::FilterConfig* fc) {
  const YAML::Node s =
      r.section(root, "robot", "robot",
                {"wheel_radius_m", "track_width_m", "mount_x_m", "mount_y_m", "mount_yaw_rad"});
  if (!s.IsMap()) return;
  for (const auto& kv : s) {
    std::string err;
    const std::string key = kv.first.Scalar();
    if (!kv.second.IsScalar()) r.fail(kv.second, "robot." + key, "expected a value");
    if (!settings::apply(key, kv.second.Scalar(), r.where(kv.second) + ": robot." + key, fc,
                         &err)) {
      throw ConfigError(err);
    }
  }
}

void read_extraction(Reader& r, const YAML::Node& root, estimator::ReflectorConfig* x) {
  const char* d = "extraction";
  const YAML::Node s =
      r.section(root, d, d,
                {"pole_radius_m", "max_range_gap_m", "max_gap_beams", "width_tolerance_m",
                 "narrow_tolerance_m", "min_beams", "min_standout_m", "standout_search_beams",
                 "min_range_m", "max_range_m"});
  if (!s.IsMap()) return;
  auto f = [&](const char* key, double lo, double hi, float* out) {
    double v = *out;
    r.number(s, key, d, lo, hi, &v);
    *out = static_cast<float>(v);
  };
  f("pole_radius_m", 1e-4, 10.0, &x->pole_radius_m);
  f("max_range_gap_m", 1e-4, 10.0, &x->max_range_gap_m);
  r.integer(s, "max_gap_beams", d, 0, 100, &x->max_gap_beams);
  f("width_tolerance_m", 0.0, 10.0, &x->width_tolerance_m);
  f("narrow_tolerance_m", 0.0, 10.0, &x->narrow_tolerance_m);
  r.integer(s, "min_beams", d, 1, 1000, &x->min_beams);
  f("min_standout_m", -1.0, 1.0, &x->min_standout_m);
  r.integer(s, "standout_search_beams", d, 0, 100, &x->standout_search_beams);
  f("min_range_m", 0.0, 1000.0, &x->min_range_m);
  f("max_range_m", 0.01, 1000.0, &x->max_range_m);
  if (x->min_range_m >= x->max_range_m) {
    r.fail(s, "extraction.min_range_m", "must be below extraction.max_range_m");
  }
}

void read_modbus(Reader& r, const YAML::Node& root, ModbusSettings* m, double* hold_s) {
  const YAML::Node s = r.section(root, "modbus", "modbus",
                                 {"enabled", "bind_address", "port", "word_order", "max_clients",
                                  "stale_after_s", "idle_timeout_s", "fault_hold_s"});
  if (!s.IsMap()) return;
  r.boolean(s, "enabled", "modbus", &m->enabled);
  r.text(s, "bind_address", "modbus", &m->server.bind_address);
  r.integer(s, "port", "modbus", 0, 65535, &m->server.port);
  std::string wo;
  if (r.scalar(s, "word_order", "modbus", &wo) &&
      !pm::parse_word_order(wo.c_str(), &m->server.word_order)) {
    r.fail(r.last(), "modbus.word_order", "'" + wo + "' is not one of: ABCD, CDAB, BADC, DCBA");
  }
  r.integer(s, "max_clients", "modbus", 1, 1000, &m->server.max_clients);
  double stale = m->server.stale_after_ms * 1e-3, idle = m->server.idle_timeout_ms * 1e-3;
  r.number(s, "stale_after_s", "modbus", 0.001, 60.0, &stale);
  r.number(s, "idle_timeout_s", "modbus", 0.0, 86400.0, &idle);
  m->server.stale_after_ms = static_cast<int>(std::lround(stale * 1e3));
  m->server.idle_timeout_ms = static_cast<int>(std::lround(idle * 1e3));
  r.number(s, "fault_hold_s", "modbus", 0.0, 3600.0, hold_s);
}

void read_start(Reader& r, const YAML::Node& root, const estimator::FilterConfig& filter,
                StartSettings* st) {
  const YAML::Node s = r.section(root, "start", "start", {"mode", "map_file", "global"});
  if (!s.IsMap()) return;
  st->localise = r.choice(s, "mode", "start", {"slam", "localise"}, 0) == 1;
  if (!st->localise) {
    for (const char* k : {"map_file", "global"}) {
      if (s[k]) r.fail(s[k], std::string("start.") + k, "only with start.mode: localise");
    }
    return;
  }
  r.boolean(s, "global", "start", &st->global);
  r.text(s, "map_file", "start", &st->map_file);
  if (st->map_file.empty()) {
    r.fail(s, "start.map_file", "missing (the saved map to localise on, docs/map_format.md)");
  }
  // The map is read here, so that a missing or damaged file is a configuration error (exit 2,
  // `--check` sees it) and not a failure after the devices are open.
  std::string err;
  if (mapio::load_map_file(st->map_file, &st->map, &err) != mapio::LoadStatus::kOk) {
    r.fail(s["map_file"], "start.map_file", err);
  }
  if (st->map.poles.empty()) {
    r.fail(s["map_file"], "start.map_file", st->map_file + ": the map has no poles to localise on");
  }
  if (static_cast<int64_t>(st->map.poles.size()) > filter.localisation.map_capacity) {
    r.fail(s["map_file"], "start.map_file",
           st->map_file + ": " + std::to_string(st->map.poles.size()) +
               " poles, more than filter.loc_map_capacity " +
               std::to_string(filter.localisation.map_capacity));
  }
}

}  // namespace

const char* to_string(LidarProtocol p) {
  switch (p) {
    case LidarProtocol::kLms2xx:
      return "lms2xx";
    case LidarProtocol::kColaA:
      return "cola-a";
    case LidarProtocol::kColaB:
      return "cola-b";
  }
  return "?";
}

bool parse_config(const std::string& text, const std::string& name, DaemonConfig* out,
                  std::string* error) {
  Reader r(name);
  DaemonConfig c;
  c.file = name;
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw ConfigError(r.where(root) + ": expected a mapping of sections");
    r.check_keys(root, "",
                 {"lidar", "encoders", "gyro", "robot", "extraction", "filter", "backend",
                  "runtime", "modbus", "map", "logging", "start"});
    read_lidar(r, root, &c.lidar);
    read_encoders(r, root, &c.encoders);
    read_gyro(r, root, c.encoders, &c.gyro);
    read_robot(r, root, &c.filter);
    std::string err;
    if (!settings::apply_yaml_filter(root["filter"], name, &c.filter, &err)) {
      throw ConfigError(err);
    }
    const char* why = nullptr;
    if (estimator::validate(c.filter, &why) != estimator::Status::kOk) {
      throw ConfigError(name + ": filter: " + (why != nullptr ? why : "invalid"));
    }
    if (c.filter.geometry.gyro_turn && !c.gyro.enabled) {
      // Without a gyro every step would fall back to the encoders' turn.
      throw ConfigError(name +
                        ": filter.gyro_turn: needs a gyro: section (the yaw-rate sensor on the "
                        "encoders' CAN bus); set it false or configure the gyro");
    }
    c.extraction.max_range_m = c.filter.sensor.max_range_m;
    read_extraction(r, root, &c.extraction);
    c.backend = r.choice(root, "backend", "", {"cpu", "cuda"}, 0) == 0 ? "cpu" : "cuda";
    const YAML::Node rt = r.section(root, "runtime", "runtime",
                                    {"motion", "odometry_only_after_s", "max_odometry_gap_s"});
    c.runtime.motion = r.choice(rt, "motion", "runtime", {"per_scan", "per_input"}, 0) == 0
                           ? runtime::MotionPolicy::kPerScan
                           : runtime::MotionPolicy::kPerInput;
    c.runtime.odometry_only_after_us = 300000;
    r.micros(rt, "odometry_only_after_s", "runtime", 0.0, 60.0, &c.runtime.odometry_only_after_us);
    r.micros(rt, "max_odometry_gap_s", "runtime", 0.0, 60.0, &c.max_odometry_gap_us);
    read_modbus(r, root, &c.modbus, &c.fault_hold_s);
    const YAML::Node m = r.section(root, "map", "map", {"file", "save_period_s"});
    r.text(m, "file", "map", &c.map_file);
    r.number(m, "save_period_s", "map", 0.0, 86400.0, &c.map_save_period_s);
    if (c.map_save_period_s > 0.0 && c.map_file.empty()) {
      r.fail(m["save_period_s"], "map.save_period_s", "needs map.file");
    }
    const YAML::Node lg = r.section(root, "logging", "logging", {"trajectory", "status_period_s"});
    r.text(lg, "trajectory", "logging", &c.trajectory);
    r.number(lg, "status_period_s", "logging", 0.0, 86400.0, &c.status_period_s);
    read_start(r, root, c.filter, &c.start);
  } catch (const ConfigError& e) {
    if (error) *error = e.what();
    return false;
  } catch (const YAML::Exception& e) {
    if (error) {
      *error = name +
               (e.mark.is_null() ? ""
                                 : ":" + std::to_string(e.mark.line + 1) + ":" +
                                       std::to_string(e.mark.column + 1)) +
               ": " + e.msg;
    }
    return false;
  }
  *out = c;
  return true;
}

bool load_config(const std::string& path, DaemonConfig* out, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error) *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  std::stringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path, out, error);
}

}  // namespace poleslam::daemon
