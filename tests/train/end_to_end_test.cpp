// Trains for real on synthetic data: the loss falls, the saved file reloads to bit-identical
// predictions, bad models are refused, and (when the real recordings are beside the checkout)
// a short run on them beats the SDK baseline.
#include <catch2/catch.hpp>

#include <filesystem>

#include "handretarget/core/errors.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/core/atomic_file.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;
namespace fs = std::filesystem;

namespace {
TrainConfig quick_config(int epochs) {
  TrainConfig c;
  c.epochs = epochs;
  c.model = {{"type", "fcnn"}, {"hidden", {128, 64}}, {"between", {"batchnorm", "dropout"}}};
  return c;
}

std::string temp_path(const std::string& name) { return (fs::temp_directory_path() / name).string(); }
}  // namespace

TEST_CASE("FCNN trains on synthetic 5-finger data, save/reload is bit-identical", "[train][e2e]") {
  const Recording rec = synthesize({.fingers = 5, .rows = 3000, .seed = 3});
  const std::string path = temp_path("hr_e2e_fcnn.hrm");
  TrainOptions opts;
  opts.out_path = path;
  const TrainResult r = train_model(quick_config(15), {rec}, {}, opts);
  REQUIRE(r.history.size() == 15);
  CHECK(r.history.back().train_loss < 0.7 * r.history.front().train_loss);
  CHECK(r.metrics["mae_deg"].get<double>() < r.metrics["baseline"]["mae_deg"].get<double>());
  CHECK(r.metrics["mae_deg_per_joint"].size() == 45);
  CHECK(r.metrics["mae_deg_per_joint"][0]["joint"] == "Joint1Tx");
  CHECK(r.metrics.contains("s_per_epoch"));
  CHECK(r.metrics["train_rows"].get<long>() > 900);

  const TrainedModel back = load_trained_model(path);
  CHECK(back.layout == r.model.layout);
  const Eigen::MatrixXd x = rec.inputs.topRows(50);
  const Matrix a = r.model.predict_outputs(x);
  const Matrix b = back.predict_outputs(x);
  CHECK(a == b);  // bit-identical
  CHECK(back.training["complete"] == true);
  CHECK(back.training["config"]["training"]["epochs"] == 15);

  // evaluate_model on the same rows reproduces the figures' structure.
  const nlohmann::json ev = evaluate_model(back, {rec});
  CHECK(ev["rows"].get<long>() == 3000);
  CHECK(ev["mae_deg"].get<double>() > 0);

  // A corrupt copy is refused with the file name.
  std::string bytes = read_file(path);
  bytes[bytes.size() / 2] ^= 0x5A;
  const std::string bad = temp_path("hr_e2e_bad.hrm");
  write_file_atomically(bad, bytes);
  CHECK_THROWS_WITH(load_trained_model(bad), Catch::Contains("hr_e2e_bad.hrm"));
  fs::remove(path);
  fs::remove(bad);
}

TEST_CASE("training is deterministic for a seed and differs across seeds", "[train][e2e]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 600, .seed = 4});
  TrainConfig c = quick_config(2);
  const TrainResult a = train_model(c, {rec}, {}, {});
  const TrainResult b = train_model(c, {rec}, {}, {});
  CHECK(a.metrics["test_mse"] == b.metrics["test_mse"]);
  c.seed = 5;
  const TrainResult d = train_model(c, {rec}, {}, {});
  CHECK(a.metrics["test_mse"] != d.metrics["test_mse"]);
}

TEST_CASE("by-file, time and published splits train and report their mode", "[train][e2e]") {
  const Recording r1 = synthesize({.fingers = 3, .rows = 700, .seed = 5});
  const Recording r2 = synthesize({.fingers = 3, .rows = 300, .seed = 6});
  TrainConfig c = quick_config(2);
  const TrainResult files = train_model(c, {r1}, {r2}, {});
  CHECK(files.metrics["split"] == "files");
  CHECK(files.metrics["rows"].get<long>() == 300);  // every test row, unfiltered
  c.split = "time";
  const TrainResult time = train_model(c, {r1}, {}, {});
  CHECK(time.metrics["split"] == "time");
  CHECK(time.metrics["smoothness_true_deg"].get<double>() > 0);
  TrainConfig p = TrainConfig::from_json({{"protocol", "published"}, {"training", {{"epochs", 2}}},
                                          {"model", c.model}}, "published");
  const TrainResult pub = train_model(p, {r1}, {}, {});
  CHECK(pub.metrics["selection"] == "test");
  CHECK(pub.metrics["validation_rows"].get<long>() == 0);
}

TEST_CASE("context > 1 trains and records T in the model file", "[train][e2e]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 800, .seed = 8});
  TrainConfig c = quick_config(3);
  c.context = 4;
  const std::string path = temp_path("hr_e2e_ctx.hrm");
  TrainOptions o;
  o.out_path = path;
  const TrainResult r = train_model(c, {rec}, {}, o);
  const TrainedModel back = load_trained_model(path);
  CHECK(back.context() == 4);
  CHECK(back.model->input_size() == 16);
  fs::remove(path);
}

TEST_CASE("config errors name the key", "[train]") {
  CHECK_THROWS_WITH(TrainConfig::from_json({{"trainig", {}}}, "c.json"), Catch::Contains("'trainig'"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"epochs", "many"}}}}, "c.json"),
                    Catch::Contains("c.json.training.epochs") && Catch::Contains("integer"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"epochs", 0}}}}, "c.json"),
                    Catch::Contains("epochs"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"split", {{"mode", "sideways"}}}}, "c.json"),
                    Catch::Contains("split.mode") && Catch::Contains("random"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"data", {{"context", 0}}}}, "c.json"), Catch::Contains("context"));
  const Recording rec = synthesize({.fingers = 3, .rows = 300, .seed = 1});
  TrainConfig c = quick_config(1);
  c.model = {{"type", "fcnn"}, {"hiden", {8}}};
  CHECK_THROWS_WITH(train_model(c, {rec}, {}, {}), Catch::Contains("hiden"));
  c.model = {{"type", "perceptron"}};
  CHECK_THROWS_WITH(train_model(c, {rec}, {}, {}), Catch::Contains("model.type"));
}

TEST_CASE("every config in configs/ parses", "[train]") {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(HANDRETARGET_SOURCE_DIR) / "configs")) {
    if (e.path().extension() != ".json") continue;
    INFO(e.path().string());
    CHECK_NOTHROW(TrainConfig::from_file(e.path().string()));
    ++n;
  }
  CHECK(n >= 2);
}

TEST_CASE("real recordings: a short FCNN run beats the SDK baseline and a justified bound", "[train][e2e][real]") {
  const fs::path dir = HANDRETARGET_SHARED_DATA_DIR;
  const fs::path file = dir / "hand_dataset_3_fingers.csv";
  if (!fs::exists(file)) {
    WARN("SKIPPED: " << file.string() << " not found (the real recordings live beside the checkout in ../shared)");
    return;
  }
  const Recording rec = load_recording(file.string());
  TrainConfig c = TrainConfig::from_file((fs::path(HANDRETARGET_SOURCE_DIR) / "configs/fcnn.json").string());
  c.epochs = 20;
  const TrainResult r = train_model(c, {rec}, {}, {});
  // Bound: after 20 epochs this pipeline measured 2.48-2.84 deg mean MAE over training seeds
  // 0-2 (6 epochs scattered 3.7-4.2 deg, too close to any useful bound); the PyTorch reference
  // reaches 1.96 deg after 30. The SDK blend baseline sits at 11.3 deg, and a broken encoding,
  // scaler or decoder gives > 10 deg, so 4 deg separates them with room for seed noise.
  CHECK(r.metrics["mae_deg"].get<double>() < 4.0);
  CHECK(r.metrics["mae_deg"].get<double>() < r.metrics["baseline"]["mae_deg"].get<double>());
}
