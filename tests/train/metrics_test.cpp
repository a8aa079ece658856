#include <catch2/catch.hpp>

#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/train/baseline.h"
#include "handretarget/train/metrics.h"
#include "handretarget/train/svg_plot.h"

using namespace handretarget;

TEST_CASE("circular difference is the short way round the circle", "[train]") {
  CHECK(circular_abs_diff_deg(179, -179) == Approx(2.0));
  CHECK(circular_abs_diff_deg(-179, 179) == Approx(2.0));
  CHECK(circular_abs_diff_deg(10, 350) == Approx(20.0));
  CHECK(circular_abs_diff_deg(0, 180) == Approx(180.0));
  CHECK(circular_abs_diff_deg(-90, 90) == Approx(180.0));
  CHECK(circular_abs_diff_deg(725, 5) == Approx(0.0).margin(1e-9));
  CHECK(circular_abs_diff_deg(30, 45) == Approx(15.0));
}

TEST_CASE("angle metrics: per-angle MAE, worst, smoothness within segments", "[train]") {
  Eigen::MatrixXd pred(3, 2), truth(3, 2);
  pred << 0, 179, 10, -179, 20, 170;
  truth << 1, -179, 10, 179, 22, 171;
  // col 0 errors 1, 0, 2 -> 1; col 1 errors 2, 2, 1 -> 5/3
  const AngleMetrics m = angle_metrics(pred, truth, {0, 0, 1});
  CHECK(m.mae_deg_per_angle[0] == Approx(1.0));
  CHECK(m.mae_deg_per_angle[1] == Approx(5.0 / 3.0));
  CHECK(m.mae_deg == Approx((1.0 + 5.0 / 3.0) / 2));
  CHECK(m.mae_deg_worst == Approx(5.0 / 3.0));
  // only rows 0->1 are consecutive: pred changes 10 and 2 (179 -> -179), truth 9 and 2
  CHECK(m.smoothness_pred_deg == Approx(6.0));
  CHECK(m.smoothness_true_deg == Approx(5.5));
}

TEST_CASE("angle metrics: geodesic error per joint, p95, worst joint, smoothness", "[train][rotation]") {
  // Layout "T": 3 joints. Each value below is worked out by hand from single-axis rotations:
  // two rotations about one axis differ by the difference of their angles; Unity's twin
  // (180 - x, y + 180, z + 180) is the same rotation; and Rx(a) against Rz(b) has
  // trace(Rx(-a) Rz(b)) = cos b + cos a cos b + cos a, so cos(theta) = (trace - 1) / 2.
  const HandLayout layout = HandLayout::from_letters("T");
  Eigen::MatrixXd pred(2, 9), truth(2, 9);
  //       joint 0        joint 1 (twin of Rx(30))   joint 2
  pred << 10, 0, 0, /**/ 150, 180, 180, /**/ 90, 0, 0,     //
      35, 0, 0, /**/ 150, 180, 180, /**/ 0, 0, -170;       //
  truth << 0, 0, 0, /**/ 30, 0, 0, /**/ 0, 0, 90,          //
      5, 0, 0, /**/ 30, 0, 0, /**/ 0, 0, 170;              //
  // Errors: row 0: 10, 0, 120 (Rx(90) vs Rz(90): cos = (0 - 1) / 2); row 1: 30, 0, 20 (the wrap).
  const AngleMetrics m = angle_metrics(pred, truth, {0, 0});
  REQUIRE(m.geod_deg_per_joint.size() == 3);
  CHECK(m.geod_deg_per_joint[0] == Approx(20.0));
  CHECK(m.geod_deg_per_joint[1] == Approx(0.0).margin(1e-9));
  CHECK(m.geod_deg_per_joint[2] == Approx(70.0));
  CHECK(m.geod_deg == Approx(30.0));
  CHECK(m.geod_deg_worst == Approx(70.0));
  CHECK(m.geod_worst_joint == 2);
  // sorted 0, 0, 10, 20, 30, 120; position 0.95 * 5 = 4.75 -> 30 + 0.75 * 90
  CHECK(m.geod_deg_p95 == Approx(97.5));
  // The twin costs the Euler MAE (120, 180, 180) but no geodesic error.
  CHECK(m.mae_deg_per_angle[3] == Approx(120.0));
  // Frame to frame: predicted joint 0 moves 25, joint 1 not at all, joint 2 from Rx(90) to
  // Rz(-170): cos = (cos 170 - 1) / 2; recorded: 5, 0, 80.
  const double pi = std::acos(-1.0);
  const double j2 = std::acos((std::cos(170.0 * pi / 180.0) - 1.0) / 2.0) * 180.0 / pi;
  CHECK(m.geod_smoothness_pred_deg == Approx((25.0 + 0.0 + j2) / 3.0));
  CHECK(m.geod_smoothness_true_deg == Approx(85.0 / 3.0));

  const nlohmann::json j = angle_metrics_json(m, layout);
  CHECK(j["geod_deg"].get<double>() == Approx(30.0));
  CHECK(j["geod_deg_p95"].get<double>() == Approx(97.5));
  CHECK(j["geod_deg_worst_joint"] == "Joint3T");
  REQUIRE(j["geod_deg_per_joint"].size() == 3);
  CHECK(j["geod_deg_per_joint"][0]["joint"] == "Joint1T");
  CHECK(j["geod_deg_per_joint"][0]["name"] == layout.joint_name(0));
  CHECK(j["geod_deg_per_joint"][2]["geod_deg"].get<double>() == Approx(70.0));
  CHECK(j["geod_smoothness_true_deg"].get<double>() == Approx(85.0 / 3.0));
  // Rows that are not consecutive frames give no smoothness: NaN in the struct, null in JSON
  // (a random split's test rows), not a misleading 0.
  const AngleMetrics apart = angle_metrics(pred, truth, {0, 1});
  CHECK(std::isnan(apart.geod_smoothness_pred_deg));
  CHECK(std::isnan(apart.smoothness_true_deg));
  CHECK(std::isnan(angle_metrics(pred, truth).geod_smoothness_pred_deg));
  const nlohmann::json ja = angle_metrics_json(apart, layout);
  CHECK(ja["smoothness_pred_deg"].is_null());
  CHECK(ja["smoothness_true_deg"].is_null());
  CHECK(ja["geod_smoothness_pred_deg"].is_null());
  CHECK(ja["geod_smoothness_true_deg"].is_null());
  CHECK_THROWS_AS(angle_metrics_json(m, HandLayout::from_letters("TI")), ShapeError);
}

TEST_CASE("angle metrics: p95 of one value, and of an even spread", "[train][rotation]") {
  // A single row and joint: every percentile is that value.
  Eigen::MatrixXd p(1, 3), t(1, 3);
  p << 0, 42, 0;
  t << 0, 0, 0;
  CHECK(angle_metrics(p, t).geod_deg_p95 == Approx(42.0));
  // 21 rows with y errors 0, 1, ..., 20 deg: p95 is at position 19 exactly.
  Eigen::MatrixXd p2 = Eigen::MatrixXd::Zero(21, 3), t2 = Eigen::MatrixXd::Zero(21, 3);
  for (int i = 0; i < 21; ++i) p2(i, 1) = (i * 8) % 21;  // 0..20 in shuffled order (8 and 21 are coprime)
  CHECK(angle_metrics(p2, t2).geod_deg_p95 == Approx(19.0));
  CHECK(angle_metrics(p2, t2).geod_deg == Approx(10.0));
}

TEST_CASE("SDK blend baseline recovers authored poses exactly", "[train]") {
  // Angles generated by the blend itself: angle = open (1-c) + closed c, far from the wrap.
  const HandLayout layout = HandLayout::from_letters("TIM");
  const int n = 200;
  Eigen::MatrixXd in(n, 4), ang(n, layout.n_angles());
  for (int i = 0; i < n; ++i) {
    const double c = (i % 50) / 49.0;
    in.row(i) << c, 1 - c, 0.5 * c, 0.3;
    for (int j = 0; j < layout.n_angles(); ++j) {
      const int f = j / 9;
      const double cl = f == 0 ? in(i, 0) : (f == 1 ? in(i, 1) : in(i, 2));
      ang(i, j) = 10.0 + j + 30.0 * cl;  // 30 deg of travel
    }
  }
  const SdkBlendBaseline b = SdkBlendBaseline::fit(layout, in, ang);
  const Eigen::MatrixXd p = b.predict(in);
  // Blending sin/cos is not blending angles: with 30 deg of travel the chord error is < 1 deg.
  const AngleMetrics m = angle_metrics(p, ang);
  CHECK(m.mae_deg < 1.0);
  CHECK(m.mae_deg > 0.0);
}

TEST_CASE("SVG charts are well-formed and carry their labels", "[train]") {
  const std::string line = line_chart_svg({{"train", {1, 2, 3}, {1.0, 0.5, 0.25}}}, {"Loss", "epoch", "loss", true});
  CHECK(line.rfind("<svg", 0) == 0);
  CHECK(line.find("</svg>") != std::string::npos);
  CHECK(line.find("polyline") != std::string::npos);
  const std::string bars = bar_chart_svg({"Joint1Tx", "A&B"}, {"model"}, {{1.0, 2.0}}, {"MAE", "deg"});
  CHECK(bars.find("Joint1Tx") != std::string::npos);
  CHECK(bars.find("A&amp;B") != std::string::npos);  // escaped
}
