// Trains for real on synthetic data: the loss falls, the saved file reloads to bit-identical
// predictions, bad models are refused, and (when the real recordings are beside the checkout)
// a short run on them beats the SDK baseline.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "handretarget/core/errors.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_file.h"
#include "handretarget/train/metrics.h"
#include "handretarget/train/trainer.h"
#include "support/memory_limit.h"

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
  REQUIRE(r.report.history.size() == 15);
  CHECK(r.report.history.back().train_loss < 0.7 * r.report.history.front().train_loss);
  CHECK(r.metrics["mae_deg"].get<double>() < r.metrics["baseline"]["mae_deg"].get<double>());
  CHECK(r.metrics["mae_deg_per_angle"].size() == 45);
  CHECK(r.metrics["mae_deg_per_angle"][0]["angle"] == "Joint1Tx");
  CHECK(r.metrics["mae_deg_per_angle"][44]["angle"] == "Joint3Pz");
  // The old name, for one version: the same values.
  REQUIRE(r.metrics["mae_deg_per_joint"].size() == 45);
  CHECK(r.metrics["mae_deg_per_joint"][6]["joint"] == "Joint3Tx");
  CHECK(r.metrics["mae_deg_per_joint"][7]["mae_deg"] == r.metrics["mae_deg_per_angle"][7]["mae_deg"]);
  CHECK(r.metrics["epochs_run"] == 15);
  CHECK(r.report.test.angles.mae_deg_per_angle.size() == 45);
  CHECK(r.metrics["mae_deg"].get<double>() == r.report.test.angles.mae_deg);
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

namespace {
// A model file's bytes with its one wall-clock figure (training.figures.s_per_epoch) zeroed:
// everything else a run writes must repeat exactly. Re-serialised through the container writer,
// so the comparison covers the header and every tensor's bytes without assuming their layout.
std::string without_timing(const std::string& path) {
  ParsedModelFile f = parse_model_file(read_file(path), path);
  REQUIRE(f.header["training"]["figures"].contains("s_per_epoch"));
  f.header["training"]["figures"]["s_per_epoch"] = 0;
  for (const char* key : {"tensors", "data_bytes", "data_crc32"}) f.header.erase(key);
  return serialize_model_file(f.header, f.tensors);
}
}  // namespace

TEST_CASE("training is deterministic: two runs write the same model file bytes", "[train][e2e]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 600, .seed = 4});
  for (int threads : {1, 2}) {
    INFO("threads " << threads);
    TrainConfig c = quick_config(2);
    c.threads = threads;
    const std::string pa = temp_path("hr_det_a.hrm"), pb = temp_path("hr_det_b.hrm"), pc = temp_path("hr_det_c.hrm");
    TrainOptions oa, ob, oc;
    oa.out_path = pa;
    ob.out_path = pb;
    oc.out_path = pc;
    train_model(c, {rec}, {}, oa);
    train_model(c, {rec}, {}, ob);
    // Parsing and re-serialising reproduces a file byte for byte, so comparing re-serialised
    // files compares the files themselves, timing figure aside.
    {
      const ParsedModelFile f = parse_model_file(read_file(pa), pa);
      nlohmann::json header = f.header;
      for (const char* key : {"tensors", "data_bytes", "data_crc32"}) header.erase(key);
      CHECK(serialize_model_file(header, f.tensors) == read_file(pa));
    }
    const std::string a = without_timing(pa);
    CHECK(a == without_timing(pb));
    // The comparison can fail: another training seed changes the bytes.
    c.seed = 5;
    train_model(c, {rec}, {}, oc);
    CHECK(a != without_timing(pc));
    // And it looks at the weights, not only the header: the same header with one float changed.
    ParsedModelFile f = parse_model_file(read_file(pa), pa);
    f.header["training"]["figures"]["s_per_epoch"] = 0;
    for (const char* key : {"tensors", "data_bytes", "data_crc32"}) f.header.erase(key);
    f.tensors.back().value(0, 0) = std::nextafter(f.tensors.back().value(0, 0), 1e9f);
    CHECK(serialize_model_file(f.header, f.tensors) != a);
    for (const auto& p : {pa, pb, pc}) fs::remove(p);
  }
}

TEST_CASE("by-file, time and published splits train and report their mode", "[train][e2e]") {
  const Recording r1 = synthesize({.fingers = 3, .rows = 700, .seed = 5});
  const Recording r2 = synthesize({.fingers = 3, .rows = 300, .seed = 6});
  TrainConfig c = quick_config(2);
  const TrainResult files = train_model(c, {r1}, {r2}, {});
  CHECK(files.metrics["split"] == "files");
  CHECK(files.metrics["rows"].get<long>() == 300);  // every test row, unfiltered
  c.split = SplitMode::kTime;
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

TEST_CASE("a failed allocation while preparing the data is one ConfigError naming the size", "[train]") {
  if (!handretarget::testing::kCanLimitMemory) {
    WARN("SKIPPED: address-space limits do not work in this build (sanitizers) or on this system");
    return;
  }
  // 20000 rows at context 256 need 20000 x 1024 doubles (164 MB) of windowed inputs; the child
  // may allocate 64 MB more than it holds.
  const std::string what = handretarget::testing::outcome_with_memory_limit(64L << 20, [] {
    const Recording rec = synthesize({.fingers = 3, .rows = 20000, .seed = 1});
    TrainConfig c = quick_config(1);
    c.context = 256;
    train_model(c, {rec}, {}, {});
  });
  CHECK_THAT(what, Catch::Equals("train: not enough memory for 20000 rows at data.context 256 (the windowed inputs "
                                 "alone take 164 MB) and the model; use fewer rows, a smaller data.context or a "
                                 "smaller model"));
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

TEST_CASE("figures over no rows are refused, saying what removed the rows", "[train][e2e][rows]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 600, .seed = 3});
  TrainConfig c = quick_config(1);
  c.threads = 1;
  const TrainedModel m = train_model(c, {rec}, {}, {}).model;

  // eval: an outlier filter that drops every row (a z-score of 1e-300 keeps only exact means).
  CHECK_THROWS_WITH(evaluate_model(m, {rec}, 1e-300),
                    Catch::Contains("outlier filter (--filter 1e-300) dropped all 600 rows"));
  CHECK(evaluate_model(m, {rec}, 0.0)["rows"] == 600);
  // The metrics themselves refuse no rows, whoever calls them.
  CHECK_THROWS_WITH(angle_metrics(Eigen::MatrixXd(0, 27), Eigen::MatrixXd(0, 27)), Catch::Contains("no rows"));

  // train: a filter that leaves no training rows, a split that leaves no validation rows.
  TrainConfig tight = c;
  tight.zscore_threshold = 1e-300;
  CHECK_THROWS_WITH(train_model(tight, {rec}, {}, {}),
                    Catch::Contains("0 training") && Catch::Contains("the outlier filter (z > 1e-300) then dropped"));
  TrainConfig no_val = c;
  no_val.filter = false;
  no_val.split = SplitMode::kTime;
  no_val.validation_fraction = 1e-9;  // of 480 training rows: none
  CHECK_THROWS_WITH(train_model(no_val, {rec}, {}, {}),
                    Catch::Contains("0 validation") && Catch::Contains("1 validation row") &&
                        Catch::Contains("the split gave"));
  // A test file the filter empties (filter_test "always").
  TrainConfig test_filtered = c;
  test_filtered.filter_test = FilterTest::kAlways;
  Recording odd = synthesize({.fingers = 3, .rows = 50, .seed = 4});
  odd.angles.setConstant(179.0);  // far from the training rows' statistics in every angle
  CHECK_THROWS_WITH(train_model(test_filtered, {rec}, {odd}, {}),
                    Catch::Contains(" 0 test rows") && Catch::Contains("the test files 50"));
}
