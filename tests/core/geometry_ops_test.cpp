#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/geometry.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/random.h"
#include "support/gradcheck.h"

namespace handretarget {
namespace {

using testing::check_gradients;
using testing::GradcheckOptions;

constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d random_rotation(Rng& rng) {
  return Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal())
      .normalized()
      .toRotationMatrix();
}

Eigen::Vector3d random_axis(Rng& rng) {
  return Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
}

// Entries of magnitude in [lo, hi] with random signs: 3-vectors of norm >= lo * sqrt(3).
Matrix away_from_zero(Index r, Index c, Rng& rng, double lo = 0.3, double hi = 1.0) {
  Matrix m(r, c);
  for (Index i = 0; i < m.size(); ++i) {
    m.data()[i] = static_cast<float>(rng.uniform(lo, hi) * (rng.uniform() < 0.5 ? -1 : 1));
  }
  return m;
}

void put_6d(Matrix& m, Index i, Index j, const Eigen::Matrix3d& r) {
  for (int c = 0; c < 3; ++c) {
    m(i, 6 * j + c) = static_cast<float>(r(c, 0));
    m(i, 6 * j + 3 + c) = static_cast<float>(r(c, 1));
  }
}

void put_quat(Matrix& m, Index i, Index j, const Eigen::Quaterniond& q) {
  m(i, 4 * j) = static_cast<float>(q.w());
  m(i, 4 * j + 1) = static_cast<float>(q.x());
  m(i, 4 * j + 2) = static_cast<float>(q.y());
  m(i, 4 * j + 3) = static_cast<float>(q.z());
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

TEST_CASE("3-vector ops: forward values", "[rotation]") {
  Matrix a(1, 6), b(1, 6);
  a << 3, 4, 0, 1, 0, 0;
  b << 0, 0, 2, 0, 1, 0;
  const Tensor ta(a), tb(b);
  const Matrix n = normalize3(ta).value();
  CHECK(n(0, 0) == Approx(0.6f));
  CHECK(n(0, 1) == Approx(0.8f));
  CHECK(n(0, 3) == 1.0f);
  CHECK(normalize3(Tensor(Matrix::Zero(2, 3))).value().isZero(0.0f));

  const Matrix c = cross3(ta, tb).value();
  CHECK(c(0, 0) == 8.0f);  // (3,4,0) x (0,0,2) = (8,-6,0)
  CHECK(c(0, 1) == -6.0f);
  CHECK(c(0, 2) == 0.0f);
  CHECK(c(0, 5) == 1.0f);  // e_x x e_y = e_z

  const Matrix d = dot3(ta, tb).value();
  REQUIRE(d.cols() == 2);
  CHECK(d(0, 0) == 0.0f);
  CHECK(dot3(ta, ta).value()(0, 0) == 25.0f);

  Matrix s(1, 2);
  s << 2, -1;
  const Matrix sc = scale3(ta, Tensor(s)).value();
  CHECK(sc(0, 1) == 8.0f);
  CHECK(sc(0, 3) == -1.0f);

  const Matrix g = gather_columns(ta, {5, 0, 0}).value();
  CHECK(g(0, 0) == 0.0f);
  CHECK(g(0, 1) == 3.0f);
  CHECK(g(0, 2) == 3.0f);

  CHECK_THROWS_AS(cross3(ta, Tensor(Matrix::Zero(1, 3))), ShapeError);
  CHECK_THROWS_AS(normalize3(Tensor(Matrix::Zero(1, 4))), ShapeError);
  CHECK_THROWS_AS(scale3(ta, Tensor(Matrix::Zero(1, 3))), ShapeError);
  CHECK_THROWS_AS(gather_columns(ta, {6}), ShapeError);
}

TEST_CASE("atan2_norm3: angles, and finite gradients at the kink", "[rotation]") {
  Matrix s(1, 9), c(1, 3);
  s << 0, 0, 0, 0, 2, 0, 0, 0, 0;
  c << 2, 0, -1;
  Tensor ts(s, true), tc(c, true);
  const Tensor out = atan2_norm3(ts, tc);
  CHECK(out.value()(0, 0) == 0.0f);
  CHECK(out.value()(0, 1) == Approx(kPi / 2));
  CHECK(out.value()(0, 2) == Approx(kPi));
  sum(out).backward();
  CHECK(ts.grad().allFinite());
  CHECK(tc.grad().allFinite());
  CHECK(ts.grad().row(0).segment<3>(0).isZero(0.0f));  // subgradient 0 at s = 0
  CHECK(tc.grad()(0, 1) == Approx(-0.5f));

  // atan2(0, 0): zero gradients, no NaN.
  Tensor z3(Matrix::Zero(1, 3), true), z1(Matrix::Zero(1, 1), true);
  sum(atan2_norm3(z3, z1)).backward();
  CHECK(z3.grad().isZero(0.0f));
  CHECK(z1.grad().isZero(0.0f));
}

TEST_CASE("3-vector ops: gradients", "[rotation][grad]") {
  Rng rng(1);
  const Matrix a = away_from_zero(4, 9, rng), b = away_from_zero(4, 9, rng);
  const Matrix s = testing::random_matrix(4, 3, rng);
  check_gradients([](const std::vector<Tensor>& in) { return normalize3(in[0]); }, {a});
  check_gradients([](const std::vector<Tensor>& in) { return cross3(in[0], in[1]); }, {a, b});
  check_gradients([](const std::vector<Tensor>& in) { return dot3(in[0], in[1]); }, {a, b});
  check_gradients([](const std::vector<Tensor>& in) { return scale3(in[0], in[1]); }, {a, s});
  check_gradients(
      [](const std::vector<Tensor>& in) {
        return gather_columns(in[0], {8, 0, 3, 0});
      },
      {a});
  // Away from |s| = 0, where the angle has its cone kink.
  check_gradients([](const std::vector<Tensor>& in) { return atan2_norm3(in[0], in[1]); }, {a, s});
  // Below eps normalize3 is a plain scaling.
  const Matrix tiny = Matrix::Constant(1, 3, 1e-9f);
  check_gradients([](const std::vector<Tensor>& in) { return normalize3(in[0], 1.0f); },
                  {tiny + away_from_zero(1, 3, rng, 0.05, 0.1)});
}

TEST_CASE("unstandardize: x * scale + mean, with gradients", "[rotation][grad]") {
  Matrix x(2, 2);
  x << 1, 2, 3, 4;
  RowVector mean(2), scale(2);
  mean << 10, -10;
  scale << 2, 0.5;
  const Matrix y = unstandardize(Tensor(x), mean, scale).value();
  CHECK(y(0, 0) == 12.0f);
  CHECK(y(1, 1) == -8.0f);
  CHECK_THROWS_AS(unstandardize(Tensor(x), RowVector::Zero(3), scale), ShapeError);
  check_gradients([&](const std::vector<Tensor>& in) { return unstandardize(in[0], mean, scale); },
                  {x});
}

TEST_CASE("rot6d_to_matrix_rows: Gram-Schmidt recovers rotations", "[rotation]") {
  Rng rng(2);
  const Index n = 20, k = 3;
  Matrix x(n, 6 * k), noisy(n, 6 * k);
  std::vector<Eigen::Matrix3d> rs;
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) {
      rs.push_back(random_rotation(rng));
      put_6d(x, i, j, rs.back());
    }
  }
  // Gram-Schmidt is invariant to scaling a1 and to adding a1 to a2.
  noisy = x;
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) {
      for (int c = 0; c < 3; ++c) {
        noisy(i, 6 * j + 3 + c) += 0.5f * x(i, 6 * j + c);
        noisy(i, 6 * j + c) *= 2.0f;
      }
    }
  }
  for (const Matrix* in : {&x, &noisy}) {
    const RotationColumns cols = rot6d_to_matrix_rows(Tensor(*in));
    for (Index i = 0; i < n; ++i) {
      for (Index j = 0; j < k; ++j) {
        const Eigen::Matrix3d& r = rs[i * k + j];
        for (int c = 0; c < 3; ++c) {
          CHECK(std::abs(cols.c0.value()(i, 3 * j + c) - r(c, 0)) < 1e-5);
          CHECK(std::abs(cols.c1.value()(i, 3 * j + c) - r(c, 1)) < 1e-5);
          CHECK(std::abs(cols.c2.value()(i, 3 * j + c) - r(c, 2)) < 1e-5);
        }
      }
    }
  }
  CHECK_THROWS_AS(rot6d_to_matrix_rows(Tensor(Matrix::Zero(2, 9))), ShapeError);
}

TEST_CASE("rot6d_to_matrix_rows: gradients of each column", "[rotation][grad]") {
  Rng rng(4);
  Matrix x(3, 12);
  for (Index i = 0; i < 3; ++i) {
    for (Index j = 0; j < 2; ++j) put_6d(x, i, j, random_rotation(rng));
  }
  x += testing::random_matrix(3, 12, rng, -0.2,
                              0.2);  // off the orthonormal set, still far from degenerate
  check_gradients([](const std::vector<Tensor>& in) { return rot6d_to_matrix_rows(in[0]).c0; },
                  {x});
  check_gradients([](const std::vector<Tensor>& in) { return rot6d_to_matrix_rows(in[0]).c1; },
                  {x});
  check_gradients([](const std::vector<Tensor>& in) { return rot6d_to_matrix_rows(in[0]).c2; },
                  {x});
}

// Pairs (pred, target) of 6D rows and quaternion rows whose rotations differ by known angles.
struct Pairs {
  Matrix p6, t6, pq, tq;
  std::vector<double> angle;  // radians, row-major over [n, k]
};

Pairs make_pairs(Rng& rng, Index n, Index k, const std::vector<double>& angles_deg) {
  Pairs out{Matrix(n, 6 * k), Matrix(n, 6 * k), Matrix(n, 4 * k), Matrix(n, 4 * k), {}};
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) {
      const double theta = angles_deg[(i * k + j) % angles_deg.size()] * kPi / 180.0;
      const Eigen::Matrix3d base = random_rotation(rng);
      const Eigen::Matrix3d other =
          base * Eigen::AngleAxisd(theta, random_axis(rng)).toRotationMatrix();
      put_6d(out.t6, i, j, base);
      put_6d(out.p6, i, j, other);
      Eigen::Quaterniond qb(base), qo(other);
      if (rng.uniform() < 0.5) qo.coeffs() *= -1.0;  // the angle ignores the sign
      put_quat(out.tq, i, j, qb);
      put_quat(out.pq, i, j, qo);
      out.angle.push_back(angle_between(base, other));
    }
  }
  return out;
}

TEST_CASE("rotation_angle and quat_angle match the double-precision angle", "[rotation]") {
  Rng rng(6);
  const std::vector<double> degs = {0.0, 1e-3, 0.01, 0.5, 10, 45, 90, 135, 170, 179.9, 180.0};
  const Index n = 11, k = 3;
  const Pairs pr = make_pairs(rng, n, k, degs);
  const Matrix a6 =
      rotation_angle(rot6d_to_matrix_rows(Tensor(pr.p6)), rot6d_to_matrix_rows(Tensor(pr.t6)))
          .value();
  const Matrix aq = quat_angle(Tensor(pr.pq), Tensor(pr.tq)).value();
  // Scale-free: a quaternion times 3 has the same angle.
  const Matrix aq3 = quat_angle(Tensor(Matrix(pr.pq * 3.0f)), Tensor(pr.tq)).value();
  double worst6 = 0.0, worstq = 0.0;
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) {
      const double want = pr.angle[i * k + j];
      worst6 = std::max(worst6, std::abs(a6(i, j) - want));
      worstq = std::max(worstq, std::abs(aq(i, j) - want));
      CHECK(std::abs(aq3(i, j) - aq(i, j)) < 1e-6);
    }
  }
  INFO("worst float32 angle error: rot6d " << worst6 << " rad, quat " << worstq << " rad");
  // Float inputs (rounded to ~6e-8) limit both to a few 1e-7 rad, including at 0 and 180 deg.
  CHECK(worst6 < 2e-6);
  CHECK(worstq < 2e-6);
  // Identical inputs give 0: exactly in the portable build, to float rounding (a few 1e-8 rad)
  // where -march=native lets the compiler contract products into FMAs differently per site.
  CHECK(quat_angle(Tensor(pr.tq), Tensor(pr.tq)).value().cwiseAbs().maxCoeff() < 1e-6f);
  CHECK(rotation_angle(rot6d_to_matrix_rows(Tensor(pr.t6)), rot6d_to_matrix_rows(Tensor(pr.t6)))
            .value()
            .cwiseAbs()
            .maxCoeff() < 1e-6f);
  CHECK_THROWS_AS(quat_angle(Tensor(pr.pq), Tensor(pr.t6)), ShapeError);
}

TEST_CASE("geodesic losses: mean angle, finite gradients at zero error", "[rotation]") {
  Rng rng(8);
  const Pairs pr = make_pairs(rng, 4, 3, {30.0});
  const float want = static_cast<float>(30.0 * kPi / 180.0);
  CHECK(geodesic_loss_rot6d(Tensor(pr.p6), Tensor(pr.t6)).item() == Approx(want).epsilon(1e-5));
  CHECK(geodesic_loss_quat(Tensor(pr.pq), Tensor(pr.tq)).item() == Approx(want).epsilon(1e-5));

  // At pred == target the loss is 0 and its gradient finite (the documented subgradient, 0).
  Tensor p6(pr.t6, true), pq(pr.tq, true);
  Tensor l6 = geodesic_loss_rot6d(p6, Tensor(pr.t6)), lq = geodesic_loss_quat(pq, Tensor(pr.tq));
  CHECK(std::abs(l6.item()) < 1e-6f);  // 0, up to FMA contraction in native builds
  CHECK(std::abs(lq.item()) < 1e-6f);
  l6.backward();
  lq.backward();
  CHECK(p6.grad().allFinite());
  CHECK(pq.grad().allFinite());

  // Target gets no gradient even if it asks for one.
  Tensor t6(pr.t6, true);
  geodesic_loss_rot6d(Tensor(pr.p6, true), t6).backward();
  CHECK_FALSE(t6.has_grad());
  CHECK_THROWS_AS(geodesic_loss_rot6d(Tensor(pr.p6), Tensor(pr.tq)), ShapeError);
}

TEST_CASE("geodesic losses: gradients", "[rotation][grad]") {
  Rng rng(10);
  // Angles between 20 and 150 deg: away from the kinks at 0 and 180 deg.
  const Pairs pr = make_pairs(rng, 3, 2, {20, 60, 100, 150, 45, 120});
  GradcheckOptions opt;
  opt.skip = {false, true};
  Matrix p6 = pr.p6 + testing::random_matrix(3, 12, rng, -0.1, 0.1);
  Matrix pq = pr.pq + testing::random_matrix(3, 8, rng, -0.1, 0.1);
  check_gradients([](const std::vector<Tensor>& in) { return geodesic_loss_rot6d(in[0], in[1]); },
                  {p6, pr.t6}, opt);
  check_gradients([](const std::vector<Tensor>& in) { return geodesic_loss_quat(in[0], in[1]); },
                  {pq, pr.tq}, opt);
  // The per-joint angles themselves, so the [1,1] mean cannot hide a wrong entry.
  check_gradients(
      [](const std::vector<Tensor>& in) {
        return rotation_angle(rot6d_to_matrix_rows(in[0]), rot6d_to_matrix_rows(in[1]));
      },
      {p6, pr.t6});
  check_gradients([](const std::vector<Tensor>& in) { return quat_angle(in[0], in[1]); },
                  {pq, pr.tq});
}

}  // namespace
}  // namespace handretarget
