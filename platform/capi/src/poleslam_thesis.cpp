// libpoleslam_thesis.so: the thesis's four entry points (poleslam/poleslam_thesis.h) over one
// process-wide capi::Session. The thesis's DLL kept its state in globals; so must this, and a
// lock serialises the calls.
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <string>

#include "poleslam/poleslam_thesis.h"
#include "session.hpp"
#include "units/angle.hpp"

namespace {

namespace est = poleslam::estimator;

constexpr float kCmPerM = 100.0f;

struct ThesisState {
  std::mutex mu;
  std::unique_ptr<poleslam::capi::Session> session;
  uint64_t stamp_us = 0;
  std::string error;
};

ThesisState& state() {
  static ThesisState s;  // constructed on first use: no static-initialisation order issue
  return s;
}

/// The thesis's robot and start (Appendix A): laser 49 cm ahead of the axle centre, start at
/// (0, 0, pi/2), thesis mode; wheel radius and track are the FilterConfig defaults (10 / 53 cm).
est::FilterConfig thesis_base(int n) {
  est::FilterConfig c;
  c.mode = est::Mode::kThesis;
  c.particles = n;
  c.initial_pose = {0.0f, 0.0f, poleslam::units::kHalfPiF};
  c.sensor.mount_x_m = 0.49f;
  return c;
}

void advance_clock(ThesisState& s, float period) {
  const double us = std::isfinite(period) && period > 0.0f ? std::round(period * 1e6) : 1.0;
  s.stamp_us += us < 1.0 ? 1u : static_cast<uint64_t>(us);
}

void write_center(ThesisState& s, float* pCent) {
  if (pCent == nullptr) return;
  if (!s.session) {
    pCent[0] = pCent[1] = pCent[2] = std::numeric_limits<float>::quiet_NaN();
    return;
  }
  double pose[3];
  (void)s.session->get_pose(pose, nullptr, nullptr);
  pCent[0] = static_cast<float>(pose[2]);
  pCent[1] = static_cast<float>(pose[0]) * kCmPerM;
  pCent[2] = static_cast<float>(pose[1]) * kCmPerM;
}

/// Motion and (has_scan) the scan of one iteration. Errors are kept for
/// poleslam_thesis_last_error(); the estimate stays as the last good step left it.
void iterate(float* pCent, float fiR, float fiL, float period, bool has_scan, int nM,
             const float* me) {
  ThesisState& s = state();
  std::lock_guard<std::mutex> lock(s.mu);
  try {
    if (!s.session) {
      s.error = "no filter: init() was not called or failed";
      write_center(s, pCent);
      return;
    }
    s.error.clear();
    advance_clock(s, period);
    if (s.session->predict_wheels(s.stamp_us, fiL, fiR) != POLESLAM_OK) {
      s.error = s.session->error();
    }
    if (has_scan && s.session->update_pairs(s.stamp_us, me, nM, 1.0f / kCmPerM) != POLESLAM_OK) {
      s.error = s.session->error();
    }
    write_center(s, pCent);
  } catch (const std::bad_alloc&) {
    s.error = "out of memory";
  }
}

}  // namespace

extern "C" {

POLESLAM_THESIS_API int init(int n) {
  ThesisState& s = state();
  std::lock_guard<std::mutex> lock(s.mu);
  try {
    s.session.reset();
    s.stamp_us = 0;
    if (n < 1) {
      s.error = "init: n must be at least 1 particle";
      return 0;
    }
    auto session = std::make_unique<poleslam::capi::Session>();
    const char* env = std::getenv("POLESLAM_THESIS_CONFIG");
    if (session->init(env, thesis_base(n)) != POLESLAM_OK) {
      s.error = std::string("init: ") + session->error() +
                (env != nullptr ? " (from POLESLAM_THESIS_CONFIG)" : "");
      return 0;
    }
    s.session = std::move(session);
    s.error.clear();
    return 1;
  } catch (const std::bad_alloc&) {
    s.error = "init: out of memory";
    return 0;
  }
}

POLESLAM_THESIS_API void SLAM(float* pCent, float fiR, float fiL, float period,
                              unsigned long iteration, int nM, float* me, float* l) {
  (void)iteration;  // the filter counts its scans itself (see the header)
  (void)l;          // never used by the thesis either
  iterate(pCent, fiR, fiL, period, true, nM, me);
}

POLESLAM_THESIS_API void withoutMeasurements(float* pCent, float fiR, float fiL, float period) {
  iterate(pCent, fiR, fiL, period, false, 0, nullptr);
}

POLESLAM_THESIS_API void freeP(int input) {
  (void)input;
  ThesisState& s = state();
  std::lock_guard<std::mutex> lock(s.mu);
  s.session.reset();
}

POLESLAM_THESIS_API const char* poleslam_thesis_last_error(void) {
  // Valid until the next call (documented): the string lives in the process-wide state.
  return state().error.c_str();
}

}  // extern "C"
