#include "handretarget/data/rotation.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "data/fixtures/rotation_fixtures.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"

namespace handretarget {
namespace {

using testing::kRotationFixtures;

Eigen::Matrix3d fixture_matrix(const double* m) {
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return r;
}

// |a - b| on the circle, degrees.
double circ_diff(double a, double b) { return std::abs(wrap_deg(a - b)); }

void check_canonical_range(const Eigen::Vector3d& e) {
  CHECK(e.x() >= -90.0);
  CHECK(e.x() <= 90.0);
  for (int a = 1; a < 3; ++a) {
    CHECK(e[a] > -180.0);
    CHECK(e[a] <= 180.0);
  }
}

Eigen::Vector3d random_axis(Rng& rng) {
  Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
  return v.normalized();
}

// Uniform triples plus a share within 1e-9 .. 1 deg of +-90 and exactly at it.
std::vector<Eigen::Vector3d> random_triples(Rng& rng, int n) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d e(rng.uniform(-180, 180), rng.uniform(-180, 180), rng.uniform(-180, 180));
    if (i % 3 == 1) {
      const double delta = std::pow(10.0, -rng.uniform(0.0, 9.0));
      e.x() = (i % 2 ? 90.0 : -90.0) + (rng.uniform() < 0.5 ? delta : -delta);
    } else if (i % 15 == 2) {
      e.x() = i % 2 ? 90.0 : -90.0;
    }
    out.push_back(e);
  }
  return out;
}

TEST_CASE("wrap_deg maps into (-180, 180)", "[rotation]") {
  CHECK(wrap_deg(0.0) == 0.0);
  CHECK(wrap_deg(180.0) == 180.0);
  CHECK(wrap_deg(-180.0) == 180.0);
  CHECK(wrap_deg(540.0) == 180.0);
  CHECK(wrap_deg(-540.0) == 180.0);
  CHECK(wrap_deg(190.0) == -170.0);
  CHECK(wrap_deg(-190.0) == 170.0);
  CHECK(wrap_deg(359.0) == -1.0);
  CHECK(wrap_deg(720.0) == 0.0);
  CHECK(wrap_deg(-179.5) == -179.5);
}

TEST_CASE("conversions match independently computed fixtures", "[rotation]") {
  for (const auto& f : kRotationFixtures) {
    const Eigen::Vector3d e(f.euler[0], f.euler[1], f.euler[2]);
    INFO("euler " << e.transpose());
    const Eigen::Matrix3d want = fixture_matrix(f.matrix);
    const Quat want_q{f.quat[0], f.quat[1], f.quat[2], f.quat[3]};

    CHECK((unity_euler_to_matrix(e) - want).cwiseAbs().maxCoeff() < 1e-12);

    Quat q = unity_euler_to_quat(e);
    if (q.dot(want_q) < 0) q = -q;
    CHECK(std::abs(q.w - want_q.w) + std::abs(q.x - want_q.x) + std::abs(q.y - want_q.y) +
              std::abs(q.z - want_q.z) <
          1e-12);
    CHECK((quat_to_matrix(want_q) - want).cwiseAbs().maxCoeff() < 1e-12);

    const Quat back = matrix_to_quat(want);
    CHECK(back.w >= 0.0);
    CHECK(std::abs(std::abs(back.dot(want_q)) - 1.0) < 1e-12);

    // Unity's twin (180 - x, y + 180, z + 180) is the same rotation.
    const Eigen::Vector3d twin(180.0 - e.x(), e.y() + 180.0, e.z() + 180.0);
    CHECK((unity_euler_to_matrix(twin) - want).cwiseAbs().maxCoeff() < 1e-12);

    for (const Eigen::Vector3d& c : {matrix_to_unity_euler(want), quat_to_unity_euler(want_q)}) {
      INFO("canonical " << c.transpose());
      check_canonical_range(c);
      for (int a = 0; a < 3; ++a) CHECK(circ_diff(c[a], f.canonical[a]) < 1e-9);
    }
  }
}

TEST_CASE("gimbal lock puts the free angle in y and sets z = 0", "[rotation]") {
  for (double x : {90.0, -90.0}) {
    const Eigen::Vector3d e = matrix_to_unity_euler(unity_euler_to_matrix({x, 40.0, 25.0}));
    CHECK(e.x() == Approx(x).margin(1e-12));
    CHECK(e.z() == 0.0);
    CHECK(circ_diff(e.y(), x > 0 ? 15.0 : 65.0) < 1e-9);
  }
  // Just outside the threshold (|cos x| = 1e-6) y and z are separated again.
  const double x = 90.0 - rad_to_deg(1e-6);
  const Eigen::Vector3d e = matrix_to_unity_euler(unity_euler_to_matrix({x, 40.0, 25.0}));
  CHECK(circ_diff(e.y(), 40.0) < 1e-6);
  CHECK(circ_diff(e.z(), 25.0) < 1e-6);
}

TEST_CASE("Euler -> R -> Euler -> R round trip, also near gimbal lock", "[rotation]") {
  Rng rng(7);
  double worst = 0.0, worst_q = 0.0, worst_unlocked = 0.0;
  for (const Eigen::Vector3d& e : random_triples(rng, 20000)) {
    const Eigen::Matrix3d r = unity_euler_to_matrix(e);
    const Eigen::Vector3d c = matrix_to_unity_euler(r);
    check_canonical_range(c);
    const double err = geodesic_angle_deg(r, unity_euler_to_matrix(c));
    worst = std::max(worst, err);
    if (std::hypot(r(1, 0), r(1, 1)) >= kGimbalCosEps)
      worst_unlocked = std::max(worst_unlocked, err);
    worst_q = std::max(
        worst_q,
        geodesic_angle_deg(unity_euler_to_quat(e),
                           unity_euler_to_quat(quat_to_unity_euler(unity_euler_to_quat(e)))));
    // A canonical triple away from the lock is a fixed point.
    if (std::abs(c.x()) < 89.0) {
      const Eigen::Vector3d c2 = matrix_to_unity_euler(unity_euler_to_matrix(c));
      for (int a = 0; a < 3; ++a) CHECK(circ_diff(c2[a], c[a]) < 1e-9);
    }
  }
  INFO("worst matrix round trip " << worst << " deg (outside the lock band " << worst_unlocked
                                  << " deg), quaternion " << worst_q << " deg");
  CHECK(worst < 1e-4);
  CHECK(worst_q < 1e-4);
  // The documented bounds: 2 kGimbalCosEps radians from the lock rule, rounding elsewhere.
  CHECK(worst < rad_to_deg(2.0 * kGimbalCosEps) * 1.01);
  CHECK(worst_unlocked < 1e-6);
}

TEST_CASE("quaternion and matrix agree on random rotations", "[rotation]") {
  Rng rng(11);
  for (const Eigen::Vector3d& e : random_triples(rng, 2000)) {
    const Eigen::Matrix3d r = unity_euler_to_matrix(e);
    CHECK((quat_to_matrix(unity_euler_to_quat(e)) - r).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((quat_to_matrix(matrix_to_quat(r)) - r).cwiseAbs().maxCoeff() < 1e-12);
    const Quat q = unity_euler_to_quat(e);
    CHECK(std::abs(q.norm() - 1.0) < 1e-14);
    // Scale and sign do not change the rotation.
    const Quat q3{-3 * q.w, -3 * q.x, -3 * q.y, -3 * q.z};
    CHECK((quat_to_matrix(q3) - r).cwiseAbs().maxCoeff() < 1e-12);
  }
  CHECK(quat_to_matrix(Quat{0, 0, 0, 0}).isIdentity(0.0));
}

TEST_CASE("geodesic angle is accurate near 0, 90 and 180 degrees", "[rotation]") {
  Rng rng(3);
  const double thetas[] = {0.0,  1e-7,   1e-5,  1e-3,  0.1,     1.0,          45.0, 89.999,
                           90.0, 90.001, 135.0, 179.0, 179.999, 180.0 - 1e-6, 180.0};
  for (double theta : thetas) {
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector3d axis = random_axis(rng);
      const Eigen::Matrix3d rt = Eigen::AngleAxisd(deg_to_rad(theta), axis).toRotationMatrix();
      const Eigen::Matrix3d base = unity_euler_to_matrix(
          {rng.uniform(-90, 90), rng.uniform(-180, 180), rng.uniform(-180, 180)});
      INFO("theta " << theta << " axis " << axis.transpose());
      CHECK(std::abs(geodesic_angle_deg(Eigen::Matrix3d::Identity(), rt) - theta) < 1e-6);
      CHECK(std::abs(geodesic_angle_deg(base, base * rt) - theta) < 1e-6);
      CHECK(std::abs(geodesic_angle_deg(rt, Eigen::Matrix3d::Identity()) - theta) < 1e-6);

      const double h = 0.5 * deg_to_rad(theta);
      const Quat qt{std::cos(h), std::sin(h) * axis.x(), std::sin(h) * axis.y(),
                    std::sin(h) * axis.z()};
      const Quat qb = matrix_to_quat(base);
      CHECK(std::abs(geodesic_angle_deg(Quat{}, qt) - theta) < 1e-6);
      CHECK(std::abs(geodesic_angle_deg(qb, quat_mul(qb, qt)) - theta) < 1e-6);
      CHECK(std::abs(geodesic_angle_deg(qb, -quat_mul(qb, qt)) - theta) < 1e-6);
    }
  }
  // Relative accuracy at tiny angles (acos of the trace would give 0 or ~1e-6 here).
  const Eigen::Matrix3d tiny =
      Eigen::AngleAxisd(deg_to_rad(1e-9), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  CHECK(geodesic_angle_deg(Eigen::Matrix3d::Identity(), tiny) == Approx(1e-9).epsilon(1e-6));
}

TEST_CASE("joint_geodesic_errors_deg compares joints of two angle matrices", "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("TI");
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2, layout.n_angles());
  Eigen::MatrixXd b = a;
  b(0, 3) = 30.0;            // joint 1, x
  b(1, 3 * 5 + 1) = -179.0;  // joint 5, y
  a(1, 3 * 5 + 1) = 179.0;   // 2 deg apart across the wrap
  // Twin triple of joint 2 in row 0: no error.
  b(0, 6) = 180.0;
  b(0, 7) = 180.0;
  b(0, 8) = 180.0;
  const Eigen::MatrixXd g = joint_geodesic_errors_deg(layout, a, b);
  REQUIRE(g.rows() == 2);
  REQUIRE(g.cols() == layout.n_joints());
  CHECK(g(0, 1) == Approx(30.0));
  CHECK(g(1, 5) == Approx(2.0));
  CHECK(g(0, 2) < 1e-9);
  CHECK(g.sum() == Approx(32.0));
  CHECK_THROWS_AS(joint_geodesic_errors_deg(layout, a, Eigen::MatrixXd::Zero(2, 27)), ShapeError);
  CHECK_THROWS_AS(
      joint_geodesic_errors_deg(layout, Eigen::MatrixXd::Zero(1, 18), Eigen::MatrixXd::Zero(2, 18)),
      ShapeError);
}

}  // namespace
}  // namespace handretarget
