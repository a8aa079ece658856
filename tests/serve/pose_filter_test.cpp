// The One Euro pose filter (serve/pose_filter.h), the Stream's filters and mirroring
// (data/rotation.h mirror_*): step responses worked out from the paper's formulas, Euler wrap at
// +-180, quaternion sign flips, identity when off, option checks, mirror identities.
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/data/rotation.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/serve/pose_filter.h"
#include "handretarget/serve/predictor.h"
#include "serve/serve_test_util.h"

using namespace handretarget;

namespace {

// The paper's smoothing factor, written out here independently of the filter's code.
double alpha(double dt, double fc) { return 1.0 / (1.0 + 1.0 / (2.0 * std::numbers::pi * fc * dt)); }

double geodesic_deg(const float* a, const Eigen::Vector3d& b) {
  return geodesic_angle_deg(unity_euler_to_matrix({a[0], a[1], a[2]}), unity_euler_to_matrix(b));
}

}  // namespace

TEST_CASE("One Euro step response with beta 0 is the first-order low-pass of the paper", "[serve][smooth]") {
  // One joint stepping from the rest pose to 40 deg about x at 20 Hz: about one axis the slerp
  // is linear in the angle, so frame n (n >= 1 after the step) is 40 (1 - (1 - a)^n) deg.
  OneEuroPoseFilter f(1, OneEuroOptions{1.0, 0.0, 1.0});
  float e[3] = {0.0f, 0.0f, 0.0f};
  f.apply(e, 0.0);
  CHECK(e[0] == 0.0f);
  const double a = alpha(0.05, 1.0);  // 0.2390...
  CHECK(a == Approx(0.23906).epsilon(1e-4));
  for (int n = 1; n <= 20; ++n) {
    e[0] = 40.0f;
    e[1] = e[2] = 0.0f;
    f.apply(e, 0.05 * n);
    INFO("frame " << n);
    CHECK(e[0] == Approx(40.0 * (1.0 - std::pow(1.0 - a, n))).margin(1e-4));
    CHECK(std::abs(e[1]) < 1e-4f);
    CHECK(std::abs(e[2]) < 1e-4f);
  }
}

TEST_CASE("One Euro with beta > 0 follows a fast step sooner", "[serve][smooth]") {
  // Frame 1 after a 40 deg step: speed 40 deg / 0.05 s = 13.96 rad/s, its estimate
  // a(dt, d_cutoff) * 13.96, the cut-off 1 + beta * that, and the output 40 * a(dt, cut-off).
  const double beta = 1.0;
  const double speed = alpha(0.05, 1.0) * (40.0 * std::numbers::pi / 180.0) / 0.05;
  const double expected = 40.0 * alpha(0.05, 1.0 + beta * speed);  // 23.07 deg
  OneEuroPoseFilter f(1, OneEuroOptions{1.0, beta, 1.0});
  float e[3] = {0.0f, 0.0f, 0.0f};
  f.apply(e, 0.0);
  e[0] = 40.0f;
  f.apply(e, 0.05);
  CHECK(e[0] == Approx(expected).margin(1e-4));
  CHECK(e[0] > 40.0 * alpha(0.05, 1.0) + 10.0);  // well ahead of the beta = 0 filter's 9.56 deg
}

TEST_CASE("One Euro smooths across the Euler wrap at +-180 and never sweeps through 0", "[serve][smooth]") {
  // y alternating 179 / -179 is a 2 deg wobble about y = 180; an Euler-space average would give
  // y near 0, the opposite direction.
  OneEuroPoseFilter f(1, OneEuroOptions{1.0, 0.5, 1.0});
  for (int n = 0; n < 40; ++n) {
    float e[3] = {10.0f, n % 2 == 0 ? 179.0f : -179.0f, 5.0f};
    f.apply(e, 0.05 * n);
    INFO("frame " << n << ": " << e[0] << " " << e[1] << " " << e[2]);
    CHECK(geodesic_deg(e, {10.0, 180.0, 5.0}) <= 1.0 + 1e-5);
    CHECK(std::abs(e[1]) > 170.0f);
  }
}

TEST_CASE("One Euro ignores the quaternion sign and the choice of Euler triple", "[serve][smooth]") {
  // (10, 20, 30) and (10, 20, 390) are the same rotation with quaternions of opposite sign;
  // (170, 200, 210) is the same rotation again (x -> 180 - x, y and z + 180). A filter that
  // averaged raw quaternions or triples would move; this one must stay put.
  const Eigen::Vector3d triples[3] = {{10, 20, 30}, {10, 20, 390}, {170, 200, 210}};
  const Quat q0 = unity_euler_to_quat(triples[0]), q1 = unity_euler_to_quat(triples[1]);
  REQUIRE(q0.dot(q1) < -0.999);
  REQUIRE(geodesic_angle_deg(unity_euler_to_matrix(triples[0]), unity_euler_to_matrix(triples[2])) < 1e-9);
  OneEuroPoseFilter f(1, OneEuroOptions{0.5, 0.0, 1.0});
  for (int n = 0; n < 30; ++n) {
    const Eigen::Vector3d& t = triples[n % 3];
    float e[3] = {static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())};
    f.apply(e, 0.05 * n);
    INFO("frame " << n);
    CHECK(geodesic_deg(e, triples[0]) < 1e-3);
  }
}

TEST_CASE("One Euro: a repeated time counts as the last interval, reset passes the next frame", "[serve][smooth]") {
  const OneEuroOptions o{1.0, 0.3, 1.0};
  OneEuroPoseFilter a(1, o), b(1, o);
  const float xs[4] = {0.0f, 30.0f, 60.0f, 60.0f};
  const double ta[4] = {0.0, 0.05, 0.05, 0.10};  // the third frame "arrived with" the second
  const double tb[4] = {0.0, 0.05, 0.10, 0.15};
  for (int n = 0; n < 4; ++n) {
    float ea[3] = {xs[n], 0.0f, 0.0f}, eb[3] = {xs[n], 0.0f, 0.0f};
    a.apply(ea, ta[n]);
    b.apply(eb, tb[n]);
    CHECK(ea[0] == eb[0]);
  }
  a.reset();
  float e[3] = {-20.0f, 0.0f, 0.0f};
  a.apply(e, 7.0);
  CHECK(e[0] == -20.0f);
}

TEST_CASE("One Euro: a step under kMinTimeStepS counts as a repeat, so the reply stays finite", "[serve][smooth]") {
  // rx / dt overflowed for a step of 1e-310 s (subnormal) and the reply became NaN.
  const OneEuroOptions o{1.0, 0.3, 1.0};
  for (const double step : {1e-310, 5e-324, 1e-12, kMinTimeStepS / 2}) {
    INFO(step);
    OneEuroPoseFilter a(1, o), b(1, o);
    const float xs[4] = {0.0f, 30.0f, 60.0f, 60.0f};
    // The second frame follows the first by `step`: taken as the default 1/20 s interval.
    const double ta[4] = {0.0, step, 0.05 + step, 0.10 + step};
    const double tb[4] = {0.0, 0.05, 0.10, 0.15};
    for (int n = 0; n < 4; ++n) {
      float ea[3] = {xs[n], 10.0f, -5.0f}, eb[3] = {xs[n], 10.0f, -5.0f};
      a.apply(ea, ta[n]);
      b.apply(eb, tb[n]);
      for (int k = 0; k < 3; ++k) CHECK(std::isfinite(ea[k]));
      if (n <= 1) CHECK(ea[0] == eb[0]);
      CHECK(ea[0] == Approx(eb[0]).margin(1e-3));
    }
  }
}

TEST_CASE("Smoothing options are range-checked with the option named", "[serve][smooth]") {
  CHECK(parse_one_euro("1,0.3", "--smooth").min_cutoff_hz == 1.0);
  CHECK(parse_one_euro("1,0.3", "--smooth").beta == 0.3);
  CHECK(parse_one_euro("0.5,0,2", "--smooth").d_cutoff_hz == 2.0);
  for (const char* bad : {"", "1", "1,", ",1", "a,b", "1;0.3", "1,0.3,1,1", "0,0.3", "1,-0.1", "nan,1", "1,inf",
                          "2000,1", "1,0.3,0"}) {
    INFO("'" << bad << "'");
    try {
      parse_one_euro(bad, "--smooth");
      FAIL("accepted");
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      CHECK(m.find("--smooth") != std::string::npos);
      CHECK(m.find("0.001..1000 Hz") != std::string::npos);
    }
  }
  CHECK_THROWS_AS(OneEuroPoseFilter(3, OneEuroOptions{-1.0, 0.0, 1.0}), ConfigError);
}

TEST_CASE("A stream without filters is unchanged, with them it equals the filter applied after", "[serve][smooth]") {
  const Predictor p = Predictor::from_file(test::small_fcnn_file(1));
  SynthOptions so;
  so.fingers = 3;
  so.rows = 80;
  so.seed = 21;
  const Recording rec = synthesize(so);
  Predictor::Stream plain = p.make_stream();
  Predictor::Stream off = p.make_stream(PoseFilterOptions{});
  PoseFilterOptions on;
  on.smooth = true;
  on.one_euro = {1.0, 0.3, 1.0};
  on.mirror = true;
  Predictor::Stream filtered = p.make_stream(on);
  OneEuroPoseFilter reference(p.layout().n_joints(), on.one_euro);
  const int n = p.n_angles();
  std::vector<float> a(static_cast<std::size_t>(n)), b(a), c(a);
  double worst = 0.0;
  for (Index r = 0; r < rec.inputs.rows(); ++r) {
    float in[4];
    for (int i = 0; i < 4; ++i) in[i] = static_cast<float>(rec.inputs(r, i));
    plain.predict(in, a.data());
    off.predict(in, b.data());
    REQUIRE(a == b);
    filtered.predict(in, c.data(), 0.05 * static_cast<double>(r));
    reference.apply(a.data(), 0.05 * static_cast<double>(r));
    mirror_angles_deg(a.data(), n);
    for (int k = 0; k < n; ++k) worst = std::max(worst, static_cast<double>(std::abs(a[static_cast<std::size_t>(k)] - c[static_cast<std::size_t>(k)])));
  }
  CHECK(worst == 0.0);
  // predict_batch with the filters and no times: the 20 Hz clock, the same numbers.
  const Eigen::MatrixXd batch = p.predict_batch(rec.inputs, on, {});
  Predictor::Stream again = p.make_stream(on);
  for (Index r = 0; r < rec.inputs.rows(); ++r) {
    float in[4];
    for (int i = 0; i < 4; ++i) in[i] = static_cast<float>(rec.inputs(r, i));
    again.predict(in, c.data());
    for (int k = 0; k < n; ++k) REQUIRE(batch(r, k) == c[static_cast<std::size_t>(k)]);
  }
  const std::vector<double> short_times(3, 0.0);
  CHECK_THROWS_AS(p.predict_batch(rec.inputs, on, short_times), ShapeError);
}

TEST_CASE("Mirroring: a worked example, twice is the identity, canonical triples stay canonical", "[serve][mirror]") {
  // Worked by hand: S = diag(-1, 1, 1) conjugates Rx(a) to Rx(a) and Ry(b), Rz(c) to Ry(-b),
  // Rz(-c); so (30, 40, 50) -> (30, -40, -50). Checked against S R S as matrices.
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  s(0, 0) = -1.0;
  const Eigen::Vector3d e{30.0, 40.0, 50.0};
  const Eigen::Vector3d m = mirror_unity_euler(e);
  CHECK(m.x() == 30.0);
  CHECK(m.y() == -40.0);
  CHECK(m.z() == -50.0);
  CHECK(geodesic_angle_deg(unity_euler_to_matrix(m), s * unity_euler_to_matrix(e) * s) < 1e-9);
  const Quat q = unity_euler_to_quat(e);
  CHECK(geodesic_angle_deg(mirror_quat(q), unity_euler_to_quat(m)) < 1e-9);
  // Edges: 180 stays 180 (not -180), gimbal z = 0 stays +0.
  const Eigen::Vector3d edge = mirror_unity_euler({90.0, 180.0, 0.0});
  CHECK(edge.y() == 180.0);
  CHECK(edge.z() == 0.0);
  CHECK(!std::signbit(edge.z()));
  float f[6] = {12.5f, 180.0f, -33.0f, -90.0f, -0.5f, 0.0f};
  const float orig[6] = {12.5f, 180.0f, -33.0f, -90.0f, -0.5f, 0.0f};
  mirror_angles_deg(f, 6);
  CHECK(f[1] == 180.0f);
  CHECK(f[2] == 33.0f);
  CHECK(f[4] == 0.5f);
  CHECK(!std::signbit(f[5]));
  mirror_angles_deg(f, 6);
  for (int i = 0; i < 6; ++i) CHECK(f[i] == orig[i]);
  Rng rng(5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d t = matrix_to_unity_euler(
        unity_euler_to_matrix({rng.uniform(-180.0, 180.0), rng.uniform(-180.0, 180.0), rng.uniform(-180.0, 180.0)}));
    const Eigen::Vector3d back = mirror_unity_euler(mirror_unity_euler(t));
    CHECK(back == t);
  }
}

TEST_CASE("Mirrored poses put the fingertips at the reflections of the originals", "[serve][mirror]") {
  // A finger as forward kinematics over palm-relative bone rotations: bone k starts where bone
  // k-1 ends and points along its rotation of the rest direction d_k. Reflect the rest skeleton
  // (S d_k) and mirror every rotation: each tip must be S times the original tip.
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  s(0, 0) = -1.0;
  const Eigen::Vector3d rest[3] = {{0.01, 0.0, 0.045}, {0.0, 0.003, 0.028}, {-0.002, 0.0, 0.02}};
  Rng rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Vector3d tip = {0.02, 0.0, 0.08}, tip_m = s * tip;  // the finger's base on the palm
    for (const Eigen::Vector3d& d : rest) {
      const Eigen::Vector3d e{rng.uniform(-90.0, 90.0), rng.uniform(-180.0, 180.0), rng.uniform(-180.0, 180.0)};
      tip += unity_euler_to_matrix(e) * d;
      tip_m += unity_euler_to_matrix(mirror_unity_euler(e)) * (s * d);
    }
    CHECK((tip_m - s * tip).norm() < 1e-12);
  }
}
