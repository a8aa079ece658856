// Predictor against TrainedModel::predict_angles, streams and history, threads, and the model
// files it refuses (RELIABILITY.md M1-M6 at the predictor's door).
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/core/atomic_file.h"
#include "serve/serve_test_util.h"

using namespace handretarget;

namespace {

double circular_diff_deg(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

double max_circular_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.cols() == b.cols());
  double worst = 0.0;
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    for (Eigen::Index c = 0; c < a.cols(); ++c) worst = std::max(worst, circular_diff_deg(a(r, c), b(r, c)));
  }
  return worst;
}

// Glove rows of a recording the model has not seen.
Recording fresh_inputs(int fingers, long rows) {
  SynthOptions o;
  o.fingers = fingers;
  o.rows = rows;
  o.seed = 99;
  return synthesize(o);
}

Eigen::MatrixXd stream_predict(const Predictor& p, const Eigen::MatrixXd& inputs) {
  Predictor::Stream s = p.make_stream();
  Eigen::MatrixXd out(inputs.rows(), p.n_angles());
  std::vector<float> x(4), y(static_cast<std::size_t>(p.n_angles()));
  for (Eigen::Index r = 0; r < inputs.rows(); ++r) {
    for (int i = 0; i < 4; ++i) x[static_cast<std::size_t>(i)] = static_cast<float>(inputs(r, i));
    s.predict(x.data(), y.data());
    for (int a = 0; a < p.n_angles(); ++a) out(r, a) = y[static_cast<std::size_t>(a)];
  }
  return out;
}

}  // namespace

TEST_CASE("Predictor equals TrainedModel::predict_angles within 1e-4 degrees", "[serve][predictor]") {
  const int context = GENERATE(1, 3);
  const int fingers = GENERATE(3, 5);
  CAPTURE(context, fingers);
  const TrainedModel reference = load_trained_model(test::small_fcnn_file(context, fingers));
  const Predictor p = Predictor::from_file(test::small_fcnn_file(context, fingers));
  REQUIRE(p.context() == context);
  REQUIRE(p.n_angles() == 9 * fingers);
  const Recording rec = fresh_inputs(fingers, 300);
  const Dataset windows = make_windows({rec}, context);
  const Eigen::MatrixXd expected = reference.predict_angles(windows.inputs);

  SECTION("a stream fed frame by frame (history padded with the first frame)") {
    CHECK(max_circular_diff(stream_predict(p, rec.inputs), expected) < 1e-4);
  }
  SECTION("predict_batch on the stream and on ready-made windows") {
    CHECK(max_circular_diff(p.predict_batch(rec.inputs), expected) < 1e-4);
    CHECK(max_circular_diff(p.predict_batch(windows.inputs), expected) < 1e-4);
  }
  SECTION("outputs are degrees in (-180, 180]") {
    const Eigen::MatrixXd got = p.predict_batch(rec.inputs);
    CHECK(got.allFinite());
    CHECK(got.maxCoeff() <= 180.0);
    CHECK(got.minCoeff() > -180.0);
  }
}

TEST_CASE("Predictor::Stream history: reset restarts the sequence, windows leave it alone", "[serve][predictor]") {
  const Predictor p = Predictor::from_file(test::small_fcnn_file(3));
  const Recording rec = fresh_inputs(3, 20);
  const Eigen::MatrixXd whole = stream_predict(p, rec.inputs);
  Predictor::Stream s = p.make_stream();
  std::vector<float> x(4), y(27), w(12, 0.3f), tmp(27);
  for (int r = 0; r < 5; ++r) {
    for (int i = 0; i < 4; ++i) x[static_cast<std::size_t>(i)] = static_cast<float>(rec.inputs(r + 7, i));
    s.predict(x.data(), y.data());
  }
  CHECK(s.frames() == 5);
  s.reset();
  CHECK(s.frames() == 0);
  for (int r = 0; r < 10; ++r) {
    for (int i = 0; i < 4; ++i) x[static_cast<std::size_t>(i)] = static_cast<float>(rec.inputs(r, i));
    s.predict(x.data(), y.data());
    s.predict_window(w.data(), tmp.data());  // must not disturb the history
    for (int a = 0; a < 27; ++a) REQUIRE(y[static_cast<std::size_t>(a)] == static_cast<float>(whole(r, a)));
  }
}

TEST_CASE("Predictor is shared by threads, each with its own stream", "[serve][predictor]") {
  const Predictor p = Predictor::from_file(test::small_fcnn_file(3));
  const Recording rec = fresh_inputs(3, 200);
  const Eigen::MatrixXd expected = stream_predict(p, rec.inputs);
  std::vector<Eigen::MatrixXd> got(4);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < got.size(); ++t) {
    threads.emplace_back([&, t] { got[t] = stream_predict(p, rec.inputs); });
  }
  for (auto& t : threads) t.join();
  for (const auto& g : got) CHECK(g == expected);  // bit-identical: same float path
}

TEST_CASE("Predictor survives a move, its streams keep working", "[serve][predictor]") {
  Predictor a = Predictor::from_file(test::small_fcnn_file(1));
  Predictor::Stream s = a.make_stream();
  std::vector<float> x{0.2f, 0.4f, 0.6f, 0.8f}, before(27), after(27);
  s.predict(x.data(), before.data());
  const Predictor b = std::move(a);
  s.predict(x.data(), after.data());
  CHECK(before == after);
  CHECK(b.n_angles() == 27);
}

TEST_CASE("predict_batch rejects a wrong column count, naming both shapes", "[serve][predictor]") {
  const Predictor p = Predictor::from_file(test::small_fcnn_file(3));
  const Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(5, 7);
  CHECK_THROWS_AS(p.predict_batch(bad), ShapeError);
  CHECK_THROWS_WITH(p.predict_batch(bad), Catch::Contains("[5,7]") && Catch::Contains("[N,12]"));
}

TEST_CASE("Predictor refuses bad model files with a message naming the file", "[serve][predictor][model-file]") {
  const std::string good = read_file(test::small_fcnn_file(1));
  const std::string path = (test::serve_temp_dir() / "bad.hrm").string();
  auto write = [&](const std::string& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  };
  SECTION("missing") {
    CHECK_THROWS_AS(Predictor::from_file(path + ".nope"), IoError);
    CHECK_THROWS_WITH(Predictor::from_file(path + ".nope"), Catch::Contains("bad.hrm.nope"));
  }
  SECTION("M1: truncated at every byte offset") {
    // Every proper prefix must be refused cleanly (under ASan: with no report).
    for (std::size_t n = 0; n < good.size(); ++n) {
      INFO("prefix of " << n << " bytes");
      REQUIRE_THROWS_AS(parse_trained_model(std::string_view(good).substr(0, n), "prefix"), ParseError);
    }
    write(good.substr(0, good.size() / 2));
    CHECK_THROWS_WITH(Predictor::from_file(path), Catch::Contains("bad.hrm"));
  }
  SECTION("M3: wrong magic and wrong format version") {
    std::string b = good;
    b[0] = 'X';
    write(b);
    CHECK_THROWS_WITH(Predictor::from_file(path), Catch::Contains("bad.hrm"));
    b = good;
    b[8] = static_cast<char>(99);  // uint32 version at bytes 8..11
    write(b);
    CHECK_THROWS_AS(Predictor::from_file(path), ParseError);
    CHECK_THROWS_WITH(Predictor::from_file(path), Catch::Contains("bad.hrm"));
  }
  SECTION("M5: a flipped data byte fails the checksum") {
    std::string b = good;
    b[b.size() - 3] = static_cast<char>(b[b.size() - 3] ^ 0x40);
    write(b);
    CHECK_THROWS_AS(Predictor::from_file(path), ParseError);
  }
  SECTION("M5: a NaN weight is refused") {
    TrainedModel m = load_trained_model(test::small_fcnn_file(1));
    auto state = m.model->named_state();
    REQUIRE_FALSE(state.empty());
    (*state.begin()->second)(0, 0) = std::numeric_limits<float>::quiet_NaN();
    bool refused = false;
    try {
      parse_trained_model(serialize_trained_model(m), "nan-weights");
    } catch (const std::exception&) {
      refused = true;  // either the writer or the reader refuses it
    }
    CHECK(refused);
  }
}
