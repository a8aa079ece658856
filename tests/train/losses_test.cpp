// The configured training loss: its values against rotations built by hand, gradients through the
// un-standardisation, and the config rules (a geodesic loss needs a rotation-valued encoding).
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/geometry.h"
#include "handretarget/data/encoding.h"
#include "handretarget/data/rotation.h"
#include "handretarget/train/losses.h"
#include "support/gradcheck.h"

using namespace handretarget;

namespace {

// Rows of truth triples for the 3 thumb joints, and predictions that are each joint's truth
// rotated by a known angle about a fixed axis (R_pred = R_true * AngleAxis(theta_j, axis_j)),
// so the geodesic error of joint j is theta_j by construction.
struct Case {
  Eigen::MatrixXd truth, pred;
  std::vector<double> theta_deg{30.0, 50.0, 120.0};
};

Case make_case(int rows) {
  Case c;
  const HandLayout layout = HandLayout::from_letters("T");
  c.truth.resize(rows, layout.n_angles());
  c.pred.resize(rows, layout.n_angles());
  const Eigen::Vector3d axes[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d(1, 1, 0).normalized(),
                                   Eigen::Vector3d::UnitZ()};
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d e(-60.0 + 17.0 * i + 5.0 * j, 170.0 - 41.0 * i, 25.0 * j - 13.0 * i);
      const Eigen::Matrix3d r = unity_euler_to_matrix(e);
      const Eigen::Matrix3d rp =
          r * Eigen::AngleAxisd(deg_to_rad(c.theta_deg[static_cast<std::size_t>(j)]), axes[j]).toRotationMatrix();
      const Eigen::Vector3d ep = matrix_to_unity_euler(rp);
      for (int a = 0; a < 3; ++a) {
        c.truth(i, 3 * j + a) = e(a);
        c.pred(i, 3 * j + a) = ep(a);
      }
    }
  }
  return c;
}

TrainConfig config_with(LossKind loss, const std::string& encoding, double w = 1.0) {
  TrainConfig c;
  c.loss = loss;
  c.encoding = {{"name", encoding}};
  c.geodesic_weight = w;
  return c;
}

}  // namespace

TEST_CASE("geodesic training loss: the mean angle in radians after un-standardising", "[train][rotation]") {
  const HandLayout layout = HandLayout::from_letters("T");
  const Case k = make_case(5);
  const double expected = deg_to_rad((30.0 + 50.0 + 120.0) / 3.0);
  for (const std::string enc_name : {"rot6d", "quat"}) {
    INFO(enc_name);
    auto enc = make_encoding(layout, {{"name", enc_name}});
    enc->fit(k.truth);
    const Eigen::MatrixXd et = enc->encode(k.truth), ep = enc->encode(k.pred);
    StandardScaler scaler;
    scaler.fit(et);  // a non-trivial scale and mean: the loss must undo them
    const Matrix zt = scaler.transform(et).cast<float>(), zp = scaler.transform(ep).cast<float>();

    const TrainingLoss geo(config_with(LossKind::kGeodesic, enc_name), *enc, scaler);
    const double g = geo(Tensor(zp), Tensor(zt)).item();
    CHECK(g == Approx(expected).margin(2e-5));
    CHECK(geo.evaluate(zp, zt) == Approx(g).epsilon(1e-6));

    // mse+geodesic = plain MSE in the standardised space + w * geodesic.
    const double mse_by_hand = (zp - zt).cast<double>().array().square().mean();
    const TrainingLoss both(config_with(LossKind::kMseGeodesic, enc_name, 0.5), *enc, scaler);
    CHECK(both(Tensor(zp), Tensor(zt)).item() == Approx(mse_by_hand + 0.5 * expected).epsilon(1e-5));
    CHECK(both.evaluate(zp, zt) == Approx(mse_by_hand + 0.5 * expected).epsilon(1e-5));
    CHECK(geo.evaluate(zt, zt) == Approx(0.0).margin(1e-5));
  }
}

TEST_CASE("geodesic training loss: gradients through un-standardise and decode", "[train][rotation][grad]") {
  const HandLayout layout = HandLayout::from_letters("T");
  const Case k = make_case(3);  // errors of 30, 50 and 120 deg: away from the kinks at 0 and 180
  for (const std::string enc_name : {"rot6d", "quat"}) {
    INFO(enc_name);
    auto enc = make_encoding(layout, {{"name", enc_name}});
    enc->fit(k.truth);
    StandardScaler scaler;
    scaler.fit(enc->encode(k.truth));
    const Matrix zt = scaler.transform(enc->encode(k.truth)).cast<float>();
    const Matrix zp = scaler.transform(enc->encode(k.pred)).cast<float>();
    const TrainingLoss loss(config_with(LossKind::kMseGeodesic, enc_name), *enc, scaler);
    testing::GradcheckOptions opt;
    opt.skip = {false, true};
    testing::check_gradients([&](const std::vector<Tensor>& in) { return loss(in[0], in[1]); }, {zp, zt}, opt);
  }
}

TEST_CASE("MSE training losses match the published weighting", "[train]") {
  const HandLayout layout = HandLayout::from_letters("T");
  auto enc = make_encoding(layout, {{"name", "euler-sincos"}});
  const Case k = make_case(4);
  StandardScaler scaler;
  scaler.fit(enc->encode(k.truth));
  const Matrix zt = scaler.transform(enc->encode(k.truth)).cast<float>();
  const Matrix zp = scaler.transform(enc->encode(k.pred)).cast<float>();
  const auto names = enc->column_names();
  double wsum = 0.0, sum = 0.0;
  for (Index i = 0; i < zp.rows(); ++i) {
    for (Index j = 0; j < zp.cols(); ++j) {
      const double d2 = double(zp(i, j) - zt(i, j)) * double(zp(i, j) - zt(i, j));
      const std::string& n = names[static_cast<std::size_t>(j)];
      wsum += (n.size() > 4 && n.substr(n.size() - 4) == ".sin" ? 2.0 : 1.0) * d2;
      sum += d2;
    }
  }
  const double count = static_cast<double>(zp.size());
  const TrainingLoss w(config_with(LossKind::kWeightedMse, "euler-sincos"), *enc, scaler);
  const TrainingLoss m(config_with(LossKind::kMse, "euler-sincos"), *enc, scaler);
  CHECK(w(Tensor(zp), Tensor(zt)).item() == Approx(wsum / count).epsilon(1e-5));
  CHECK(w.evaluate(zp, zt) == Approx(wsum / count).epsilon(1e-6));
  CHECK(m.evaluate(zp, zt) == Approx(sum / count).epsilon(1e-6));
}

TEST_CASE("each encoding answers for its own geodesic loss", "[train][rotation]") {
  const HandLayout layout = HandLayout::from_letters("TIM");
  // The rotation encodings give their own loss; the Euler ones have none.
  CHECK(make_encoding(layout, {{"name", "rot6d"}})->geodesic_loss() == &geodesic_loss_rot6d);
  CHECK(make_encoding(layout, {{"name", "quat"}})->geodesic_loss() == &geodesic_loss_quat);
  CHECK(make_encoding(layout, {{"name", "euler-sincos"}})->geodesic_loss() == nullptr);
  CHECK(make_encoding(layout, {{"name", "euler-raw"}})->geodesic_loss() == nullptr);
  // What configs ask before any data: the registered encoding's answer, false for other names.
  CHECK(encoding_has_geodesic_loss("rot6d"));
  CHECK(encoding_has_geodesic_loss("quat"));
  CHECK_FALSE(encoding_has_geodesic_loss("euler-sincos"));
  CHECK_FALSE(encoding_has_geodesic_loss("euler-raw"));
  CHECK_FALSE(encoding_has_geodesic_loss("rot9d"));
  // The training loss uses the encoding's: on quat rows it is the quaternion geodesic.
  const Case c = make_case(6);
  const auto quat = make_encoding(HandLayout::from_letters("T"), {{"name", "quat"}});
  StandardScaler scaler;
  const Eigen::MatrixXd enc = quat->encode(c.truth);
  scaler.fit(enc);
  const TrainingLoss loss(config_with(LossKind::kGeodesic, "quat"), *quat, scaler);
  const Tensor t(scaler.transform(enc).cast<float>());
  const Tensor p(scaler.transform(quat->encode(c.pred)).cast<float>());
  const Tensor direct = geodesic_loss_quat(unstandardize(p, scaler.mean().cast<float>(), scaler.scale().cast<float>()),
                                           unstandardize(t, scaler.mean().cast<float>(), scaler.scale().cast<float>()));
  CHECK(loss(p, t).item() == direct.item());
}

TEST_CASE("geodesic loss options: config rules name the key", "[train][rotation]") {
  using nlohmann::json;
  const TrainConfig ok = TrainConfig::from_json(
      {{"encoding", {{"name", "rot6d"}}}, {"training", {{"loss", "mse+geodesic"}, {"geodesic_weight", 0.25}}}}, "c.json");
  CHECK(ok.loss == LossKind::kMseGeodesic);
  CHECK(ok.geodesic_weight == 0.25);
  CHECK(TrainConfig::from_json(ok.to_json(), "round trip").geodesic_weight == 0.25);
  CHECK_NOTHROW(TrainConfig::from_json({{"encoding", {{"name", "quat"}}}, {"training", {{"loss", "geodesic"}}}}, "c.json"));
  // Euler encodings have no differentiable rotation path: an error, not a silent MSE.
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"loss", "geodesic"}}}}, "c.json"),
                    Catch::Contains("c.json.training.loss") && Catch::Contains("rot6d") &&
                        Catch::Contains("euler-sincos"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"encoding", {{"name", "euler-raw"}}},
                                            {"training", {{"loss", "mse+geodesic"}}}}, "c.json"),
                    Catch::Contains("training.loss") && Catch::Contains("euler-raw"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"loss", "l1"}}}}, "c.json"),
                    Catch::Contains("training.loss") && Catch::Contains("mse+geodesic"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"encoding", {{"name", "rot6d"}}},
                                            {"training", {{"geodesic_weight", -1.0}}}}, "c.json"),
                    Catch::Contains("geodesic_weight"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"geodesic_wieght", 1.0}}}}, "c.json"),
                    Catch::Contains("geodesic_wieght"));
  // A config built in code gets the same rule when the loss is built.
  const HandLayout layout = HandLayout::from_letters("T");
  auto enc = make_encoding(layout, {{"name", "euler-sincos"}});
  StandardScaler scaler;
  scaler.fit(Eigen::MatrixXd::Random(4, enc->n_encoded()));
  CHECK_THROWS_AS(TrainingLoss(config_with(LossKind::kGeodesic, "euler-sincos"), *enc, scaler), ConfigError);
}
