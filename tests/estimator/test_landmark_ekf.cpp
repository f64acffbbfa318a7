// Measurement model and landmark EKF against numerical Jacobians and a textbook EKF in double.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>

#include "estimator/landmark_ekf.hpp"
#include "units/angle.hpp"

using namespace poleslam::estimator;

namespace {
void predict_d(double px, double py, double pt, double lx, double ly, double* r, double* b) {
  *r = std::hypot(lx - px, ly - py);
  *b = std::atan2(ly - py, lx - px) - pt;
  *b = std::atan2(std::sin(*b), std::cos(*b));
}
}  // namespace

TEST_CASE("H_lm matches a central-difference numerical Jacobian") {
  const Pose2 poses[] = {{0.0f, 0.0f, 0.0f}, {1.5f, -2.0f, 2.5f}, {-3.0f, 4.0f, -1.2f}};
  const float lms[][2] = {{3.0f, 1.0f}, {-2.0f, 0.5f}, {0.3f, -6.0f}};
  for (const Pose2& p : poses) {
    for (const auto& l : lms) {
      float r = 0.0f, b = 0.0f;
      Mat2 h{0.0f, 0.0f, 0.0f, 0.0f};
      REQUIRE(predict_observation(p, l[0], l[1], &r, &b, &h));
      const double eps = 1e-6;
      double rp, bp, rm, bm;
      predict_d(p.x_m, p.y_m, p.theta_rad, l[0] + eps, l[1], &rp, &bp);
      predict_d(p.x_m, p.y_m, p.theta_rad, l[0] - eps, l[1], &rm, &bm);
      CHECK(h.m00 == doctest::Approx((rp - rm) / (2 * eps)).epsilon(1e-4));
      CHECK(h.m10 == doctest::Approx(std::remainder(bp - bm, 2 * poleslam::units::kPi) / (2 * eps))
                         .epsilon(1e-4));
      predict_d(p.x_m, p.y_m, p.theta_rad, l[0], l[1] + eps, &rp, &bp);
      predict_d(p.x_m, p.y_m, p.theta_rad, l[0], l[1] - eps, &rm, &bm);
      CHECK(h.m01 == doctest::Approx((rp - rm) / (2 * eps)).epsilon(1e-4));
      CHECK(h.m11 == doctest::Approx(std::remainder(bp - bm, 2 * poleslam::units::kPi) / (2 * eps))
                         .epsilon(1e-4));
      double rr, bb;
      predict_d(p.x_m, p.y_m, p.theta_rad, l[0], l[1], &rr, &bb);
      CHECK(r == doctest::Approx(rr).epsilon(1e-6));
      CHECK(b == doctest::Approx(bb).epsilon(1e-5));
    }
  }
}

TEST_CASE("invert_observation inverts predict_observation and G inverts H") {
  const Pose2 p{1.0f, 2.0f, 0.7f};
  float lx, ly;
  Mat2 g;
  invert_observation(p, 4.0f, -0.6f, &lx, &ly, &g);
  float r = 0.0f, b = 0.0f;
  Mat2 h{0.0f, 0.0f, 0.0f, 0.0f};
  REQUIRE(predict_observation(p, lx, ly, &r, &b, &h));
  CHECK(r == doctest::Approx(4.0f));
  CHECK(b == doctest::Approx(-0.6f));
  // G * H = I
  CHECK(g.m00 * h.m00 + g.m01 * h.m10 == doctest::Approx(1.0).epsilon(1e-5));
  CHECK(g.m00 * h.m01 + g.m01 * h.m11 == doctest::Approx(0.0).scale(1.0).epsilon(1e-5));
  CHECK(g.m10 * h.m00 + g.m11 * h.m10 == doctest::Approx(0.0).scale(1.0).epsilon(1e-5));
  CHECK(g.m10 * h.m01 + g.m11 * h.m11 == doctest::Approx(1.0).epsilon(1e-5));
}

TEST_CASE("EKF update equals the textbook EKF computed in double with Eigen") {
  const Pose2 pose{0.5f, -1.0f, 0.3f};
  float mx = 4.0f, my = 1.0f;
  Sym2 p{0.04f, 0.01f, 0.09f};
  const float sr = 0.03f, sb = 0.01f;
  const float z_r = 4.1f, z_b = 0.22f;
  float zr = 0.0f, zb = 0.0f;
  Mat2 h{0.0f, 0.0f, 0.0f, 0.0f};
  REQUIRE(predict_observation(pose, mx, my, &zr, &zb, &h));
  Sym2 s = congruence(h, p);
  s.a += sr * sr;
  s.c += sb * sb;
  float nr, nb;
  innovation(z_r, z_b, zr, zb, &nr, &nb);

  Eigen::Matrix2d H;
  H << h.m00, h.m01, h.m10, h.m11;
  Eigen::Matrix2d P;
  P << p.a, p.b, p.b, p.c;
  Eigen::Matrix2d R = Eigen::Vector2d(sr * sr, sb * sb).asDiagonal();
  const Eigen::Matrix2d S = H * P * H.transpose() + R;
  const Eigen::Matrix2d K = P * H.transpose() * S.inverse();
  const Eigen::Vector2d nu(nr, nb);
  const Eigen::Vector2d m_ref = Eigen::Vector2d(mx, my) + K * nu;
  const Eigen::Matrix2d P_ref = (Eigen::Matrix2d::Identity() - K * H) * P;

  CHECK(s.a == doctest::Approx(S(0, 0)).epsilon(1e-5));
  CHECK(s.b == doctest::Approx(S(0, 1)).epsilon(1e-5));
  CHECK(s.c == doctest::Approx(S(1, 1)).epsilon(1e-5));
  REQUIRE(ekf_update(&mx, &my, &p, h, s, nr, nb));
  CHECK(mx == doctest::Approx(m_ref(0)).epsilon(1e-5));
  CHECK(my == doctest::Approx(m_ref(1)).epsilon(1e-5));
  CHECK(p.a == doctest::Approx(P_ref(0, 0)).epsilon(1e-4));
  CHECK(p.b == doctest::Approx(0.5 * (P_ref(0, 1) + P_ref(1, 0))).epsilon(1e-4));
  CHECK(p.c == doctest::Approx(P_ref(1, 1)).epsilon(1e-4));
  // The posterior is tighter than the prior.
  CHECK(p.a < 0.04f);
  CHECK(p.c < 0.09f);
}

TEST_CASE("log likelihood is the bivariate normal density") {
  Sym2 s{0.02f, 0.003f, 0.01f};
  Sym2 si;
  REQUIRE(inverse(s, &si));
  const float v0 = 0.1f, v1 = -0.05f;
  const float d2 = quad(si, v0, v1);
  const double detv = 0.02 * 0.01 - 0.003 * 0.003;
  const double expected =
      std::log(std::exp(-0.5 * d2) / (2 * poleslam::units::kPi * std::sqrt(detv)));
  CHECK(gaussian_log_likelihood(d2, det(s)) == doctest::Approx(expected).epsilon(1e-5));
  CHECK_FALSE(inverse(Sym2{1.0f, 1.0f, 1.0f}, &si));  // singular
}
