// Fine-tuning (train/finetune.h): the base preprocessing kept exactly, the time-ordered tail
// validated on (with FinetuneValidation::kTail), the best epoch kept (the base counts), heads-only freezing, the lineage in the
// header, and a reload that predicts the same.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/random.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_checkpoint.h"
#include "handretarget/io/sha256.h"
#include "handretarget/nn/linear.h"
#include "handretarget/train/config.h"
#include "handretarget/train/finetune.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("handretarget-finetune-test-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

Recording synth3(long rows, std::uint64_t seed, double outliers = 0.01) {
  SynthOptions so;
  so.fingers = 3;
  so.rows = rows;
  so.seed = seed;
  so.outlier_fraction = outliers;
  return synthesize(so);
}

TrainedModel small_base(const Recording& rec) {
  const nlohmann::json cfg = {
      {"model", {{"type", "fcnn"}, {"hidden", {48, 24}}, {"between", {"batchnorm", "none"}}}},
      {"data", {{"filter", false}}},
      {"training", {{"epochs", 6}, {"batch_size", 64}, {"seed", 1}}}};
  return train_model(TrainConfig::from_json(cfg, "finetune-test"), {rec}, {}, TrainOptions{}).model;
}

// Another user: the same hand motions, but a glove whose sensors read a compressed, offset range
// (a calibration the base model never saw).
Recording other_user(long rows, std::uint64_t seed) {
  Recording r = synth3(rows, seed, 0.0);
  r.inputs = (0.6 * r.inputs.array() + 0.3).matrix();
  return r;
}

// The base through its file bytes, as finetune gets it from disk.
TrainedModel load_trained_model_copy(const TrainedModel& m) {
  return parse_trained_model(serialize_trained_model(m), "base.hrm");
}

// A network whose names would mislead a prefix rule: its body is called "out" and its one head
// "readout" (registered in the head role).
class RenamedHeads : public Model {
 public:
  explicit RenamedHeads(const ModelIo& io)
      : io_(io), rng_(11), body_(LinearOptions{io.frame_inputs, 16, true}, rng_),
        readout_(LinearOptions{16, io.outputs, true}, rng_) {
    register_module("out", body_);
    register_module("readout", readout_, ModuleRole::kHead);
  }
  std::string kind() const override { return "renamed-heads"; }
  nlohmann::json architecture() const override { return {{"type", "renamed-heads"}}; }
  const ModelIo& io() const override { return io_; }
  Tensor forward(const Tensor& x) override {
    return readout_.forward(linear_leaky_relu(x, body_.weight(), body_.bias(), 0.1f));
  }

 private:
  ModelIo io_;
  Rng rng_;
  Linear body_;
  Linear readout_;
};

}  // namespace

TEST_CASE("finetune adapts to new data, keeps the preprocessing, records the lineage, reloads", "[train][finetune]") {
  const TrainedModel base = small_base(synth3(1500, 4));
  const std::string base_path = scratch("base.hrm").string();
  save_trained_model(base_path, base);
  Recording fresh = other_user(1000, 12);
  const std::string data_path = scratch("new.csv").string();
  write_recording(data_path, fresh);
  fresh = load_recording(data_path);

  FinetuneOptions o;
  o.epochs = 12;
  o.lr = 1e-3;
  o.out_path = scratch("tuned.hrm").string();
  o.base_path = base_path;
  o.data_paths = {data_path};
  o.validation = FinetuneValidation::kTail;
  const FinetuneResult r = finetune_model(load_trained_model(base_path), {fresh}, o);

  // The tail: the last 20% of the 1000 rows (no filter in this base), the rest trains.
  CHECK(r.report.validation_rows == 200);
  CHECK(r.report.train_rows == 800);
  CHECK(r.report.best_epoch >= 1);
  CHECK(r.report.best_validation_loss < r.report.base_validation_loss);
  CHECK(r.report.validation.geod_deg < r.report.base_validation.geod_deg);
  // The preprocessing is the base model's, untouched.
  CHECK(r.model.scaler.mean() == base.scaler.mean());
  CHECK(r.model.scaler.scale() == base.scaler.scale());
  CHECK(r.model.encoding->to_json() == base.encoding->to_json());
  CHECK(r.model.preprocessing == base.preprocessing);

  // The file: finished, no .partial left, lineage hashes of the exact bytes, same predictions.
  REQUIRE(fs::exists(o.out_path));
  CHECK(!fs::exists(partial_model_path(o.out_path)));
  const TrainedModel reloaded = load_trained_model(o.out_path);
  CHECK(is_complete_model(reloaded));
  const nlohmann::json& lineage = reloaded.training.at("finetune");
  CHECK(lineage.at("base_model").at("sha256") == sha256_hex(read_file(base_path)));
  CHECK(lineage.at("data_files").at(0).at("sha256") == sha256_hex(read_file(data_path)));
  CHECK(lineage.at("data_files").at(0).at("path") == data_path);
  CHECK(lineage.at("freeze") == "none");
  CHECK(lineage.at("best_epoch") == r.report.best_epoch);
  CHECK(lineage.at("blend_weight") == r.report.blend_weight);
  CHECK(lineage.at("rehearsal") == o.rehearsal);
  CHECK(lineage.at("distill_rows") == o.distill_rows);
  CHECK(reloaded.training.at("base_training").at("complete") == true);
  const Eigen::MatrixXd x = fresh.inputs.topRows(50);
  CHECK((reloaded.predict_angles(x) - r.model.predict_angles(x)).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("finetune validates on the time split's test block: its boundary rows", "[train][finetune][split]") {
  // 1001 rows at 0.2: the time split (data/split.h) takes rows with r / 1001 >= 0.8, rows
  // 801-1000: 200 rows (200.2 rounds down), and row 800 trains.
  const TrainedModel base = small_base(synth3(1200, 7));
  FinetuneOptions o;
  o.epochs = 1;
  o.validation = FinetuneValidation::kTail;
  const FinetuneResult r = finetune_model(load_trained_model_copy(base), {other_user(1001, 14)}, o);
  CHECK(r.report.validation_rows == 200);
  CHECK(r.report.train_rows == 801);
}

TEST_CASE("finetune --freeze heads-only changes only the output layer", "[train][finetune]") {
  const TrainedModel base = small_base(synth3(1200, 5));
  const std::string base_path = scratch("base2.hrm").string();
  save_trained_model(base_path, base);
  FinetuneOptions o;
  o.epochs = 4;
  o.lr = 1e-3;
  o.freeze = Freeze::kHeadsOnly;
  const FinetuneResult r = finetune_model(load_trained_model(base_path), {other_user(600, 13)}, o);
  REQUIRE(r.report.best_epoch >= 1);
  const auto before = base.model->named_parameters();
  const auto after = r.model.model->named_parameters();
  REQUIRE(before.size() == after.size());
  std::size_t heads = 0, changed_heads = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    INFO(before[i].first);
    const bool head = before[i].first.rfind("out.", 0) == 0;
    const bool same = before[i].second.value() == after[i].second.value();
    if (head) {
      ++heads;
      changed_heads += same ? 0 : 1;
    } else {
      CHECK(same);
    }
  }
  CHECK(heads == 2);  // out.weight, out.bias
  CHECK(changed_heads == 2);
  CHECK(r.report.trained_parameters == static_cast<std::size_t>(24 * base.encoding->n_encoded() + base.encoding->n_encoded()));
}

TEST_CASE("finetune --freeze heads-only trains the modules in the head role, whatever they are named",
          "[train][finetune]") {
  const Recording rec = synth3(600, 17, 0.0);
  TrainedModel m;
  m.layout = rec.layout;
  m.encoding = make_encoding(m.layout, {{"name", "euler-sincos"}});
  m.scaler.fit(m.encoding->encode(rec.angles));
  ModelIo io;
  io.outputs = m.encoding->n_encoded();
  io.finger_sizes = m.encoding->finger_sizes();
  m.model = std::make_unique<RenamedHeads>(io);
  std::vector<Matrix> before;
  for (const auto& [name, t] : m.model->named_parameters()) before.push_back(t.value());
  FinetuneOptions o;
  o.epochs = 3;
  o.lr = 1e-2;
  o.freeze = Freeze::kHeadsOnly;
  const FinetuneResult r = finetune_model(std::move(m), {other_user(600, 19)}, o);
  REQUIRE(r.report.best_epoch >= 1);
  const auto after = r.model.model->named_parameters();
  REQUIRE(after.size() == 4);
  CHECK(after[0].first == "out.weight");
  CHECK(after[0].second.value() == before[0]);  // the body called "out" is frozen
  CHECK(after[1].second.value() == before[1]);
  CHECK(after[2].first == "readout.weight");
  CHECK(after[2].second.value() != before[2]);  // the head called "readout" trained
  CHECK(after[3].second.value() != before[3]);
  CHECK(r.report.trained_parameters == static_cast<std::size_t>(16 * io.outputs + io.outputs));
}

TEST_CASE("finetune refuses another layout, pca-output models and too little data", "[train][finetune]") {
  const Recording rec = synth3(800, 6);
  SynthOptions five;
  five.fingers = 5;
  five.rows = 800;
  FinetuneOptions o;
  o.epochs = 1;
  CHECK_THROWS_WITH(finetune_model(small_base(rec), {synthesize(five)}, o),
                    Catch::Contains("has fingers TIMRP but the base model has TIM"));
  CHECK_THROWS_WITH(finetune_model(small_base(rec), {other_user(40, 1)}, o), Catch::Contains("give more rows"));
  const nlohmann::json cfg = {{"model", {{"type", "fcnn"}, {"hidden", {16}}, {"between", {"none"}}}},
                              {"synergy", {{"mode", "pca-output"}, {"components", 6}}},
                              {"training", {{"epochs", 1}}}};
  TrainedModel pca = train_model(TrainConfig::from_json(cfg, "t"), {rec}, {}, TrainOptions{}).model;
  CHECK_THROWS_WITH(finetune_model(std::move(pca), {rec}, o), Catch::Contains("pca-output"));
}
