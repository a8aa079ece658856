#include <catch2/catch.hpp>

#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/data/scaler.h"

using namespace handretarget;

TEST_CASE("scaler: mean and population std checked by hand", "[data][scaler]") {
  Eigen::MatrixXd x(3, 3);
  x << 1, 2, 0.1,
       3, 2, 0.1,
       5, 2, 0.1;
  StandardScaler s;
  s.fit(x);
  CHECK(s.n_features() == 3);
  CHECK(s.mean()(0) == 3.0);
  CHECK(s.mean()(1) == 2.0);
  CHECK(s.scale()(0) == Approx(std::sqrt(8.0 / 3.0)));  // 1.6329931618554521, ddof 0
  CHECK(s.scale()(1) == 1.0);                            // zero std -> 1
  CHECK(s.scale()(2) == 1.0);                            // rounding-residue std -> 1
  const Eigen::MatrixXd z = s.transform(x);
  CHECK(z(0, 0) == Approx(-1.224744871391589));
  CHECK(z(2, 0) == Approx(1.224744871391589));
  CHECK(z(1, 1) == 0.0);
  CHECK(std::abs(z(0, 2)) < 1e-15);
  CHECK((s.inverse_transform(z) - x).cwiseAbs().maxCoeff() < 1e-14);
}

TEST_CASE("scaler: one-row float inverse without allocation", "[data][scaler]") {
  const StandardScaler s(Eigen::RowVector2d(1.0, -2.0), Eigen::RowVector2d(2.0, 0.5));
  const float z[2] = {1.5f, -4.0f};
  float out[2];
  s.inverse_transform_row(z, out);
  CHECK(out[0] == 4.0f);
  CHECK(out[1] == -4.0f);
  float back[2];
  s.transform_row(out, back);
  CHECK(back[0] == 1.5f);
  CHECK(back[1] == -4.0f);
  float same[2] = {1.5f, -4.0f};
  s.inverse_transform_row(same, same);  // in place
  CHECK(same[0] == 4.0f);
}

TEST_CASE("scaler: JSON round trip is exact", "[data][scaler]") {
  Eigen::MatrixXd x = Eigen::MatrixXd::Random(20, 5);
  StandardScaler s;
  s.fit(x);
  const StandardScaler back = StandardScaler::from_json(nlohmann::json::parse(s.to_json().dump()));
  CHECK(back.mean() == s.mean());
  CHECK(back.scale() == s.scale());
  CHECK_THROWS_AS(StandardScaler::from_json({{"mean", {1.0}}}), ConfigError);
  CHECK_THROWS_AS(StandardScaler::from_json({{"mean", {1.0}}, {"scale", {0.0}}}), ConfigError);
  CHECK_THROWS_AS(StandardScaler::from_json({{"mean", {1.0, 2.0}}, {"scale", {1.0}}}), ConfigError);
  CHECK_THROWS_AS(StandardScaler::from_json({{"type", "MinMax"}, {"mean", {1.0}}, {"scale", {1.0}}}), ConfigError);
}

TEST_CASE("scaler: shape and data errors", "[data][scaler]") {
  StandardScaler s;
  CHECK_FALSE(s.fitted());
  CHECK_THROWS_AS(s.transform(Eigen::MatrixXd::Zero(1, 2)), ShapeError);
  CHECK_THROWS_AS(s.fit(Eigen::MatrixXd(0, 3)), ShapeError);
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(2, 2);
  bad(1, 1) = NAN;
  CHECK_THROWS_WITH(s.fit(bad), Catch::Contains("(1,1)"));
  s.fit(Eigen::MatrixXd::Random(4, 2));
  CHECK_THROWS_AS(s.inverse_transform(Eigen::MatrixXd::Zero(1, 3)), ShapeError);
}
