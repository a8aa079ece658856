// PCA against values worked out by hand, plus properties on random data.
//
// Hand case: the 8 cube corners (+-1)^3 have sample covariance (ddof 1) 8/7 I, so
// Z = sqrt(7/8) * corners has covariance I, and X = Z L^T + mu with L = V diag(3, 2, 1) has
// covariance V diag(9, 4, 1) V^T. With V's columns v1 = (0.6, 0.8, 0), v2 = (0.8, -0.6, 0),
// v3 = (0, 0, 1), the PCA must return exactly those components (signs by the largest-|entry|
// rule: v1's 0.8 and v2's 0.8 are positive), variances 9, 4, 1 and ratios 9/14, 4/14, 1/14.
#include <catch2/catch.hpp>

#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"
#include "handretarget/synergy/pca.h"

using namespace handretarget;

namespace {

Eigen::MatrixXd known_covariance_data() {
  Eigen::MatrixXd v(3, 3);
  v << 0.6, 0.8, 0.0,  //
      0.8, -0.6, 0.0,  //
      0.0, 0.0, 1.0;   // columns are v1, v2, v3
  const Eigen::Vector3d sd(3.0, 2.0, 1.0);
  const Eigen::MatrixXd l = v * sd.asDiagonal();
  Eigen::MatrixXd z(8, 3);
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 3; ++j) z(i, j) = ((i >> j) & 1) ? 1.0 : -1.0;
  }
  z *= std::sqrt(7.0 / 8.0);
  Eigen::MatrixXd x = z * l.transpose();
  x.rowwise() += Eigen::RowVector3d(5.0, -2.0, 0.5);
  return x;
}

Eigen::MatrixXd random_correlated(int n, int d, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd a(d, d), z(n, d);
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j < d; ++j) a(i, j) = rng.normal();
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) z(i, j) = rng.normal();
  }
  return z * a;
}

}  // namespace

TEST_CASE("PCA recovers a known covariance: components, variances and ratios", "[synergy][pca]") {
  Pca p;
  p.fit(known_covariance_data(), {.n_components = 3});
  REQUIRE(p.n_components() == 3);
  CHECK(p.mean()(0) == Approx(5.0).margin(1e-12));
  CHECK(p.mean()(1) == Approx(-2.0).margin(1e-12));
  CHECK(p.mean()(2) == Approx(0.5).margin(1e-12));
  const double expect_var[3] = {9.0, 4.0, 1.0};
  for (int k = 0; k < 3; ++k) {
    CHECK(p.explained_variance()(k) == Approx(expect_var[k]).epsilon(1e-10));
    CHECK(p.explained_variance_ratio()(k) == Approx(expect_var[k] / 14.0).epsilon(1e-10));
  }
  Eigen::MatrixXd expect(3, 3);
  expect << 0.6, 0.8, 0.0, 0.8, -0.6, 0.0, 0.0, 0.0, 1.0;
  CHECK((p.components() - expect).cwiseAbs().maxCoeff() < 1e-10);

  // mu + 2 v1 projects to (2, 0, 0); (1, -1, 0) reconstructs mu + v1 - v2.
  Eigen::MatrixXd x(1, 3);
  x << 5.0 + 1.2, -2.0 + 1.6, 0.5;
  const Eigen::MatrixXd z = p.transform(x);
  CHECK(z(0, 0) == Approx(2.0).epsilon(1e-12));
  CHECK(std::abs(z(0, 1)) < 1e-12);
  CHECK(std::abs(z(0, 2)) < 1e-12);
  Eigen::MatrixXd zz(1, 3);
  zz << 1.0, -1.0, 0.0;
  const Eigen::MatrixXd back = p.inverse_transform(zz);
  CHECK(back(0, 0) == Approx(5.0 + 0.6 - 0.8).epsilon(1e-12));
  CHECK(back(0, 1) == Approx(-2.0 + 0.8 + 0.6).epsilon(1e-12));
  CHECK(back(0, 2) == Approx(0.5).epsilon(1e-12));
}

TEST_CASE("PCA picks the component count from a variance fraction as scikit-learn does", "[synergy][pca]") {
  const Eigen::MatrixXd x = known_covariance_data();  // cumulative ratios 9/14, 13/14, 1
  auto k_for = [&](double f) {
    Pca p;
    p.fit(x, {.variance_fraction = f});
    return p.n_components();
  };
  CHECK(k_for(0.5) == 1);
  CHECK(k_for(0.64) == 1);   // 9/14 = 0.6429 > 0.64
  CHECK(k_for(0.65) == 2);
  CHECK(k_for(0.9) == 2);    // 13/14 = 0.9286
  CHECK(k_for(0.95) == 3);
  CHECK(k_for(1.0) == 3);    // never exceeded: all components
  Pca p;
  p.fit(x, {.n_components = 1});
  CHECK(p.components_for_fraction(0.90) == 2);
  CHECK(p.components_for_fraction(0.95) == 3);
  CHECK(p.full_variance_ratio().size() == 3);
}

TEST_CASE("PCA on random data: orthonormal components, exact full-rank round trip", "[synergy][pca]") {
  const Eigen::MatrixXd x = random_correlated(300, 7, 11);
  Pca p;
  p.fit(x, {.n_components = 7});
  const Eigen::MatrixXd c = p.components();
  CHECK((c * c.transpose() - Eigen::MatrixXd::Identity(7, 7)).cwiseAbs().maxCoeff() < 1e-10);
  CHECK((p.inverse_transform(p.transform(x)) - x).cwiseAbs().maxCoeff() < 1e-9);
  // The transformed columns are uncorrelated with variances equal to explained_variance.
  const Eigen::MatrixXd z = p.transform(x);
  const Eigen::MatrixXd cov = z.transpose() * z / double(x.rows() - 1);
  CHECK((cov - Eigen::MatrixXd(p.explained_variance().asDiagonal())).cwiseAbs().maxCoeff() < 1e-8);
  CHECK(p.explained_variance_ratio().sum() == Approx(1.0).epsilon(1e-12));
  for (int k = 1; k < 7; ++k) CHECK(p.explained_variance()(k) <= p.explained_variance()(k - 1));
  // Sign rule: the largest-|entry| of each component is positive.
  for (int k = 0; k < 7; ++k) {
    Eigen::Index arg;
    c.row(k).cwiseAbs().maxCoeff(&arg);
    CHECK(c(k, arg) > 0);
  }
  // A reduced PCA keeps the leading components of the full one.
  Pca q;
  q.fit(x, {.n_components = 3});
  CHECK((q.components() - c.topRows(3)).cwiseAbs().maxCoeff() < 1e-10);
  // The float row path agrees with the double path.
  const Eigen::MatrixXd zr = q.transform(x.topRows(1));
  float zf[3], out[7];
  for (int i = 0; i < 3; ++i) zf[i] = static_cast<float>(zr(0, i));
  q.inverse_transform_row(zf, out);
  const Eigen::MatrixXd back = q.inverse_transform(zr);
  for (int j = 0; j < 7; ++j) CHECK(out[j] == Approx(back(0, j)).margin(1e-4));
}

TEST_CASE("PCA JSON round trip is exact and bad records are refused", "[synergy][pca]") {
  const Eigen::MatrixXd x = random_correlated(100, 5, 3);
  Pca p;
  p.fit(x, {.variance_fraction = 0.9});
  const Pca q = Pca::from_json(nlohmann::json::parse(p.to_json().dump()));
  CHECK(q.n_components() == p.n_components());
  CHECK(q.transform(x) == p.transform(x));
  CHECK(q.full_variance_ratio() == p.full_variance_ratio());
  nlohmann::json bad = p.to_json();
  bad["mean"].erase(0);
  CHECK_THROWS_AS(Pca::from_json(bad), ConfigError);
  bad = p.to_json();
  bad.erase("components");
  CHECK_THROWS_WITH(Pca::from_json(bad), Catch::Contains("components"));
}

TEST_CASE("PCA errors name the problem", "[synergy][pca]") {
  const Eigen::MatrixXd x = random_correlated(20, 4, 5);
  Pca p;
  CHECK_THROWS_AS(p.fit(x, {.n_components = 5}), ConfigError);
  CHECK_THROWS_AS(p.fit(x, {.variance_fraction = 1.5}), ConfigError);
  CHECK_THROWS_AS(p.fit(x.topRows(1), {.n_components = 1}), ShapeError);
  p.fit(x, {.n_components = 2});
  CHECK_THROWS_WITH(p.transform(Eigen::MatrixXd::Zero(2, 3)), Catch::Contains("4 columns"));
  CHECK_THROWS_AS(p.inverse_transform(Eigen::MatrixXd::Zero(2, 3)), ShapeError);
}
