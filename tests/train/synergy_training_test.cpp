// Each synergy mode end to end on synthetic data: the loss falls, the model file reloads to
// identical predictions (and the Predictor's float path agrees), plus config errors and the
// autoencoder's training routine.
#include <catch2/catch.hpp>

#include <filesystem>
#include <functional>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/io/model_file.h"
#include "handretarget/train/synergy_training.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;
namespace fs = std::filesystem;

namespace {

TrainConfig synergy_config(const std::string& model, const nlohmann::json& synergy, int epochs) {
  nlohmann::json j;
  if (model == "fcnn") {
    j["model"] = {{"type", "fcnn"}, {"hidden", {64, 32}}, {"between", {"batchnorm", "dropout"}}};
  } else {
    j["model"] = {{"type", "transformer"}, {"d_model", 16}, {"heads", 2}, {"layers", 1}, {"ff", 32},
                  {"embed_hidden", 16}, {"head_hidden", 16}};
  }
  j["training"] = {{"epochs", epochs}, {"batch_size", 32}};
  j["synergy"] = synergy;
  return TrainConfig::from_json(j, "test-config");
}

void check_mode(const std::string& model, const nlohmann::json& synergy, Index expect_outputs) {
  const Recording rec = synthesize({.fingers = 3, .rows = 900, .seed = 12});
  const std::string path = (fs::temp_directory_path() / ("hr_syn_" + model + "_" +
                            synergy["mode"].get<std::string>() + ".hrm")).string();
  TrainOptions opts;
  opts.out_path = path;
  const TrainResult r = train_model(synergy_config(model, synergy, 6), {rec}, {}, opts);
  REQUIRE(r.report.history.size() == 6);
  CHECK(r.report.history.back().train_loss < r.report.history.front().train_loss);
  CHECK(r.report.history.back().val_loss < r.report.history.front().val_loss * 1.05);
  CHECK(r.model.model->output_size() == expect_outputs);
  CHECK(r.metrics["synergy"]["mode"] == synergy["mode"]);
  CHECK(std::isfinite(r.metrics["mae_deg"].get<double>()));

  const TrainedModel back = load_trained_model(path);
  CHECK(enum_name(back.synergy_mode, kSynergyModeNames) == synergy["mode"].get<std::string>());
  const Eigen::MatrixXd x = rec.inputs.topRows(40);
  CHECK(back.predict_outputs(x) == r.model.predict_outputs(x));
  const Eigen::MatrixXd angles = back.predict_angles(x);
  CHECK(angles == r.model.predict_angles(x));
  // The serving path (float, allocation-free) applies the same inverse PCA / decoding.
  const Predictor pred(load_trained_model(path));
  const Eigen::MatrixXd served = pred.predict_batch(x);
  Eigen::MatrixXd diff = (served - angles).cwiseAbs();
  diff = diff.cwiseMin((360.0 - diff.array()).matrix());
  CHECK(diff.maxCoeff() < 1e-2);
  // Figures of a reloaded model equal the trained one's.
  const nlohmann::json ev_a = evaluate_model(back, {rec});
  const nlohmann::json ev_b = evaluate_model(r.model, {rec});
  CHECK(ev_a["test_mse"] == ev_b["test_mse"]);
  fs::remove(path);
}

}  // namespace

TEST_CASE("synergy pca-output trains an FCNN on k components and reloads identically", "[train][synergy][e2e]") {
  // 27 angles -> 42 euler-sincos targets; 15 of 62 scales to round(15 * 42 / 62) = 10.
  check_mode("fcnn", {{"mode", "pca-output"}, {"components", 15}, {"components_of", 62}}, 10);
}

TEST_CASE("synergy pca-output with a variance fraction and the constraint", "[train][synergy][e2e]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 600, .seed = 2});
  const TrainResult r = train_model(
      synergy_config("fcnn", {{"mode", "pca-output"}, {"variance", 0.99}, {"constraint", true}}, 3), {rec}, {}, {});
  const int k = r.metrics["synergy"]["components"];
  CHECK(k >= 1);
  CHECK(k <= 42);
  CHECK(r.metrics["synergy"]["explained_variance_ratio_kept"].get<double>() > 0.99);
  CHECK(r.model.model->output_size() == k);
}

TEST_CASE("synergy pca-output drives the Transformer's synergy layer", "[train][synergy][e2e]") {
  check_mode("transformer", {{"mode", "pca-output"}, {"components", 10}}, 10);
}

TEST_CASE("synergy pca-loss trains and reloads identically", "[train][synergy][e2e]") {
  check_mode("fcnn", {{"mode", "pca-loss"}, {"components", 20}}, 42);
}

TEST_CASE("synergy ae-latent with constraint trains and reloads identically", "[train][synergy][e2e]") {
  check_mode("fcnn",
             {{"mode", "ae-latent"}, {"latent", 10}, {"constraint", true}, {"beta", 0.5},
              {"autoencoder", {{"epochs", 5}, {"hidden", {64, 32}}}}},
             42);
}

TEST_CASE("synergy pca-loss plus the plain MSE term (gamma) trains and reloads identically", "[train][synergy][e2e]") {
  check_mode("fcnn", {{"mode", "pca-loss"}, {"components", 10}, {"gamma", 1.0}}, 42);
}

TEST_CASE("synergy gamma adds exactly gamma times the base loss", "[train][synergy]") {
  // Data of rank 3 in 6 columns; a 2-component pca-loss, then the same with gamma = 0.5.
  Rng rng(8);
  Eigen::MatrixXd latent(200, 3), mix(3, 6);
  for (Index i = 0; i < latent.size(); ++i) latent.data()[i] = rng.normal();
  for (Index i = 0; i < mix.size(); ++i) mix.data()[i] = rng.normal();
  const Eigen::MatrixXd y = latent * mix;
  SynergyConfig c;
  c.mode = SynergyMode::kPcaLoss;
  c.components = 2;
  TrainedModel m0, m1;
  const SynergyObjective plain(c, m0, y, Eigen::MatrixXd());
  c.gamma = 0.5;
  const SynergyObjective with_mse(c, m1, y, Eigen::MatrixXd());
  Matrix p(5, 6), t(5, 6);
  for (Index i = 0; i < p.size(); ++i) {
    p.data()[i] = static_cast<float>(rng.normal());
    t.data()[i] = static_cast<float>(rng.normal());
  }
  const SynergyObjective::BaseLoss base = [](const Tensor& a, const Tensor& b) { return mse(a, b); };
  const double l0 = plain.loss(Tensor(p), Tensor(t), base).item();
  const double l1 = with_mse.loss(Tensor(p), Tensor(t), base).item();
  const double mse_ref = static_cast<double>((p - t).squaredNorm()) / static_cast<double>(p.size());
  CHECK(l1 == Approx(l0 + 0.5 * mse_ref).epsilon(1e-5));
  CHECK(with_mse.report().gamma == 0.5);
  CHECK(with_mse.report().to_json()["gamma"].get<double>() == 0.5);
}

TEST_CASE("train_autoencoder lowers the reconstruction loss and freezes the result", "[train][synergy]") {
  Rng rng(4);
  Matrix latent(400, 2), mix(2, 6);
  for (Index i = 0; i < latent.size(); ++i) latent.data()[i] = static_cast<float>(rng.normal());
  for (Index i = 0; i < mix.size(); ++i) mix.data()[i] = static_cast<float>(rng.normal());
  const Matrix data = latent * mix;  // rank 2 in 6 columns
  AutoencoderOptions o;
  o.in = 6;
  o.hidden = {32, 16};
  o.latent = 2;
  Autoencoder ae(o, 3);
  SynergyConfig c;
  c.ae_epochs = 40;
  c.ae_batch_size = 16;
  const AutoencoderTrainResult res = train_autoencoder(ae, data.topRows(320), data.bottomRows(80), c);
  REQUIRE(res.val_loss.size() == 40);
  CHECK(res.val_loss[static_cast<std::size_t>(res.best_epoch - 1)] < 0.3 * res.train_loss.front());
  for (const Tensor& p : ae.parameters()) CHECK_FALSE(p.requires_grad());
}

TEST_CASE("synergy config errors name the key", "[train][synergy][config]") {
  auto parse = [](const nlohmann::json& syn) { return TrainConfig::from_json({{"synergy", syn}}, "cfg"); };
  CHECK_THROWS_WITH(parse({{"mode", "pca-output"}}), Catch::Contains("synergy") && Catch::Contains("components"));
  CHECK_THROWS_WITH(parse({{"mode", "pca"}}), Catch::Contains("synergy.mode"));
  CHECK_THROWS_WITH(parse({{"mode", "pca-loss"}, {"components", 5}, {"bogus", 1}}), Catch::Contains("bogus"));
  CHECK_THROWS_WITH(parse({{"mode", "ae-latent"}}), Catch::Contains("latent"));
  CHECK_THROWS_WITH(parse({{"mode", "pca-output"}, {"components", 5}, {"gamma", 1}}), Catch::Contains("synergy.gamma"));
  CHECK_THROWS_WITH(parse({{"mode", "pca-loss"}, {"components", 5}, {"gamma", -1}}), Catch::Contains("synergy.gamma"));
  CHECK_THROWS_WITH(parse({{"mode", "none"}, {"latent", 4}}), Catch::Contains("synergy.latent"));
  CHECK_THROWS_WITH(parse({{"mode", "pca-loss"}, {"components", 5}, {"variance", 0.9}}), Catch::Contains("variance"));
  CHECK_THROWS_WITH(parse({{"mode", "ae-latent"}, {"latent", 4}, {"autoencoder", {{"epochs", 0}}}}),
                    Catch::Contains("synergy.autoencoder.epochs"));
  const TrainConfig ok = parse({{"mode", "pca-output"}, {"components", 30}, {"components_of", 62}});
  CHECK(ok.synergy.resolve_components(42) == 20);  // the 3-finger data's 42 targets
  CHECK(ok.synergy.resolve_components(62) == 30);
  CHECK(TrainConfig::from_json(ok.to_json(), "round-trip").synergy.components_of == 62);
  // A count that does not fit the data is an error at training time naming the key.
  const TrainConfig too_many = parse({{"mode", "pca-output"}, {"components", 45}});
  const Recording rec = synthesize({.fingers = 3, .rows = 300, .seed = 1});
  CHECK_THROWS_WITH(train_model(too_many, {rec}, {}, {}), Catch::Contains("synergy.components"));
}

TEST_CASE("a model file with an inconsistent synergy record is refused", "[train][synergy][model-file]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 400, .seed = 6});
  const TrainResult r = train_model(
      synergy_config("fcnn", {{"mode", "pca-output"}, {"components", 5}}, 2), {rec}, {}, {});
  const std::string bytes = serialize_trained_model(r.model);
  CHECK_NOTHROW(parse_trained_model(bytes, "ok.hrm"));
  auto rewrite = [&](const std::function<void(nlohmann::json&)>& edit) {
    ParsedModelFile f = parse_model_file(bytes, "x");
    edit(f.header);
    return serialize_model_file(f.header, f.tensors);
  };
  CHECK_THROWS_WITH(parse_trained_model(rewrite([](nlohmann::json& h) { h["synergy"].erase("pca"); }), "a.hrm"),
                    Catch::Contains("a.hrm") && Catch::Contains("pca"));
  CHECK_THROWS_WITH(parse_trained_model(rewrite([](nlohmann::json& h) { h["synergy"]["mode"] = "pca"; }), "b.hrm"),
                    Catch::Contains("synergy.mode"));
  CHECK_THROWS_AS(parse_trained_model(rewrite([](nlohmann::json& h) { h["synergy"]["pca"]["mean"].erase(0); }), "c.hrm"),
                  ParseError);
  // Without the synergy record the model's 5 outputs do not match the 42 encoded targets.
  CHECK_THROWS_WITH(parse_trained_model(rewrite([](nlohmann::json& h) { h.erase("synergy"); }), "d.hrm"),
                    Catch::Contains("outputs"));
}

TEST_CASE("synergy autoencoder: an over-budget size is refused before it is built", "[train][synergy][config]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 300, .seed = 2});
  const TrainConfig c = synergy_config(
      "fcnn", {{"mode", "ae-latent"}, {"latent", 4}, {"autoencoder", {{"hidden", {65536, 65536}}, {"epochs", 1}}}}, 1);
  CHECK_THROWS_WITH(train_model(c, {rec}, {}, {}),
                    Catch::StartsWith("synergy.autoencoder.hidden: a synergy autoencoder of these sizes has") &&
                        Catch::Contains("more than the limit"));
}
