// The chordal mean of rotations against hand-worked cases, the per-joint ensemble of Euler
// predictions (twin triples average to the pose, not to the mean of the numbers), and the
// ensemble evaluation (members that agree give the single model's figures; mismatched members
// are refused).
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "handretarget/core/errors.h"
#include <Eigen/LU>

#include "handretarget/data/rotation.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/train/ensemble.h"
#include "handretarget/train/trainer.h"
#include "train/small_fcnn_config.h"

using namespace handretarget;

namespace {
Eigen::Matrix3d euler(double x, double y, double z) { return unity_euler_to_matrix(Eigen::Vector3d(x, y, z)); }
double deg(double r) { return r * 180.0 / std::numbers::pi; }
}  // namespace

TEST_CASE("chordal mean: hand-worked cases", "[train][ensemble]") {
  // Rotations about one axis by a and b: the matrix mean is [[c, -s], [s, c]] scaled by
  // cos((a - b) / 2) in that plane, whose polar factor is the rotation by (a + b) / 2.
  CHECK(geodesic_angle_deg(chordal_mean({euler(10, 0, 0), euler(30, 0, 0)}), euler(20, 0, 0)) < 1e-9);
  CHECK(geodesic_angle_deg(chordal_mean({euler(0, 0, 30), euler(0, 0, -30)}), Eigen::Matrix3d::Identity()) < 1e-9);
  // 0, 0 and 90 degrees about z: mean (cos, sin) = (2/3, 1/3), so the mean is atan2(1, 2) = 26.565 deg,
  // not the arithmetic 30 deg.
  const Eigen::Matrix3d m = chordal_mean({euler(0, 0, 0), euler(0, 0, 0), euler(0, 0, 90)});
  CHECK(geodesic_angle_deg(m, euler(0, 0, deg(std::atan2(1.0, 2.0)))) < 1e-9);
  CHECK(deg(std::atan2(1.0, 2.0)) == Approx(26.5650512));
  // Always a rotation.
  const Eigen::Matrix3d r = chordal_mean({euler(40, 10, -20), euler(-30, 120, 5), euler(80, -60, 170)});
  CHECK(r.determinant() == Approx(1.0));
  CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  // One rotation is its own mean.
  CHECK(geodesic_angle_deg(chordal_mean({euler(12, 34, 56)}), euler(12, 34, 56)) < 1e-9);
  CHECK_THROWS_AS(chordal_mean({}), ShapeError);
}

TEST_CASE("chordal mean of Euler predictions: twin triples are one pose", "[train][ensemble]") {
  const HandLayout layout = HandLayout::from_letters("TIM");
  const int n = layout.n_angles();
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2, n), b = Eigen::MatrixXd::Zero(2, n);
  // Row 0, joint 0: (30, 10, 0) and its twin (180 - 30, 10 + 180, 0 + 180) = (150, -170, 180),
  // the same rotation; the mean of the numbers, (90, -80, 90), is another pose.
  a.block<1, 3>(0, 0) << 30, 10, 0;
  b.block<1, 3>(0, 0) << 150, -170, 180;
  CHECK(geodesic_angle_deg(euler(30, 10, 0), euler(150, -170, 180)) < 1e-9);
  // Row 1, joint 4: 10 and 30 degrees of flexion average to 20.
  a.block<1, 3>(1, 12) << 10, 0, 0;
  b.block<1, 3>(1, 12) << 30, 0, 0;
  const Eigen::MatrixXd mean = chordal_mean_angles(layout, {a, b});
  REQUIRE(mean.rows() == 2);
  REQUIRE(mean.cols() == n);
  CHECK(mean(0, 0) == Approx(30));
  CHECK(mean(0, 1) == Approx(10));
  CHECK(mean(0, 2) == Approx(0).margin(1e-9));
  CHECK(mean(1, 12) == Approx(20));
  CHECK(mean.row(1).segment(13, 2).norm() < 1e-9);
  CHECK_THROWS_AS(chordal_mean_angles(layout, {}), ShapeError);
  CHECK_THROWS_AS(chordal_mean_angles(layout, {a, Eigen::MatrixXd::Zero(3, n)}), ShapeError);
}

TEST_CASE("ensemble evaluation: a member given twice is refused, mismatches refused",
          "[train][ensemble][e2e]") {
  const Recording train = synthesize({.fingers = 3, .rows = 800, .seed = 8});
  const Recording test = synthesize({.fingers = 3, .rows = 200, .seed = 9});
  TrainConfig c = test::small_fcnn_config(2, 16);
  c.encoding = {{"name", "rot6d"}};
  const TrainResult one = train_model(c, {train}, {test}, {});
  c.seed = 1;
  const TrainResult two = train_model(c, {train}, {test}, {});
  const nlohmann::json single = evaluate_model(one.model, {test});
  // The same model twice, as one object or as a second copy (a file loaded twice): refused,
  // naming both, wherever it stands in the list.
  CHECK_THROWS_WITH(evaluate_ensemble({&one.model, &one.model}, {"a.hrm", "./a.hrm"}, {test}),
                    Catch::Contains("./a.hrm is the same model as a.hrm"));
  const TrainedModel copy = parse_trained_model(serialize_trained_model(one.model), "copy.hrm");
  CHECK_THROWS_WITH(evaluate_ensemble({&one.model, &two.model, &copy}, {"a.hrm", "b.hrm", "copy.hrm"}, {test}),
                    Catch::Contains("copy.hrm is the same model as a.hrm"));
  const nlohmann::json pair = evaluate_ensemble({&one.model, &two.model}, {"a", "b"}, {test});
  CHECK(pair["ensemble_members"] == 2);
  CHECK(pair["rows"] == single["rows"]);
  CHECK(pair["geod_deg"].get<double>() != single["geod_deg"].get<double>());

  TrainConfig wide = c;
  wide.context = 2;
  const TrainResult other = train_model(wide, {train}, {test}, {});
  CHECK_THROWS_WITH(evaluate_ensemble({&one.model, &other.model}, {"a.hrm", "ctx2.hrm"}, {test}),
                    Catch::Contains("ctx2.hrm"));
}
