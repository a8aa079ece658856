// Test-side helper of tests/onnx/onnx_test.sh, four commands:
//
// decode OUT_DIR
//   For each target encoding, the decoder alone as ONNX (export_decode_onnx) with chosen encoded
//   rows and what the C++ decoder (StandardScaler::inverse_transform_row + decode_row, the
//   predictor's float path) makes of them, so that parity.js checks the graph's atan2, wrapping,
//   Gram-Schmidt, quaternion and gimbal rules where they matter (exact and near gimbal lock,
//   +-180, zero vectors, huge raw angles). Writes OUT_DIR/decode-<encoding>.onnx, .in.csv (encoded
//   rows) and .expected.csv (n_angles columns, degrees), "%.9g".
//
// perturb MODEL.hrm OUT.onnx [SEED]
//   The model's export with every weight and buffer multiplied by (1 + 1e-6 u), u uniform in
//   [-1, 1] from a fixed seed (default 12345): a second float implementation of the same network, whose rounding
//   differs from the first by about what ONNX Runtime's and our predictor's kernels differ by
//   (~1e-6 relative, measured). parity.js uses the angle change it causes as each row's noise
//   floor: where a model's outputs make an angle ill-conditioned (a sin/cos pair near (0, 0), a
//   raw angle with a large scaler scale), float rounding alone moves it by more than 1e-3 deg.
//
// overflow MODEL.hrm OUT.hrm
//   The model (an FCNN) with the first layer's weights from ThumbClosure and IndexClosure into its
//   first unit set to 3e38: finite, so the loader takes it, but the product overflows to Inf
//   (then NaN) whenever the two inputs sum to more than about 1.13, while the open hand (all
//   zeros) stays finite. parity.js checks the export's reply guard on it against csv's.
//
// unfinished MODEL.hrm OUT.hrm
//   The model marked "complete": false, as a killed training run's checkpoint: export refuses it.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "handretarget/data/euler_encoding.h"
#include "handretarget/data/rotation.h"
#include "handretarget/export/onnx_export.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/models/model.h"

namespace hr = handretarget;

namespace {

// Deterministic pseudo-random numbers in [-1, 1) (a fixed LCG: the cases need not be random,
// only many and spread out).
struct Lcg {
  std::uint64_t s = 12345;
  Lcg() = default;
  explicit Lcg(std::uint64_t seed) : s(seed) {}
  double next() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) / static_cast<double>(1ULL << 52) - 1.0;
  }
};

// One joint's Euler triple (degrees) near or at gimbal lock, and away from it.
std::vector<Eigen::Vector3d> interesting_triples(Lcg& rng) {
  std::vector<Eigen::Vector3d> t = {
      {90, 30, 10},      {-90, 30, 10},     {90, 0, 0},        {89.9999, 45, -20},
      {89.999, -170, 60}, {-89.99, 120, 175}, {89.9, 10, 20},    {45, 180, 180},
      {0, -179.9999, 179.9999}, {0, 0, 0},  {-30, 90, -90},    {10, 179.99999, -0.00001},
  };
  for (int i = 0; i < 40; ++i) t.push_back({90 * rng.next(), 180 * rng.next(), 180 * rng.next()});
  return t;
}

void write_csv(const std::string& path, const std::vector<std::vector<float>>& rows) {
  std::string out;
  char buf[32];
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size(); ++c) {
      std::snprintf(buf, sizeof buf, "%s%.9g", c ? "," : "", static_cast<double>(r[c]));
      out += buf;
    }
    out += "\n";
  }
  hr::write_file_atomically(path, out);
}

// Encoded rows for one encoding: each row fills every joint (or angle) with one case.
std::vector<std::vector<float>> cases(const hr::TargetEncoding& enc, Lcg& rng) {
  const hr::HandLayout& layout = enc.layout();
  const int n = enc.n_encoded();
  std::vector<std::vector<float>> rows;
  const std::string name = enc.name();
  if (name == "euler-raw" || name == "euler-sincos") {
    // Angles in degrees, including the wrap boundaries and far outside (-180, 180].
    const std::vector<double> special = {180, -180, 179.99999, -179.99999, 540.5, -900, 0, 360, -360,
                                         1e-6, -1e-6, 90, -90, 720.25, 181, -181};
    for (int r = 0; r < 30; ++r) {
      Eigen::MatrixXd angles(1, layout.n_angles());
      for (int i = 0; i < layout.n_angles(); ++i) {
        angles(0, i) = r < 4 ? special[static_cast<std::size_t>((r * 7 + i) % special.size())] : 200 * rng.next();
      }
      const Eigen::MatrixXd e = enc.encode(angles);
      std::vector<float> row(static_cast<std::size_t>(n));
      for (int c = 0; c < n; ++c) row[static_cast<std::size_t>(c)] = static_cast<float>(e(0, c));
      // Raw columns keep the unwrapped value (a network can output anything): encode() wraps them.
      for (int i = 0; i < layout.n_angles() && name == "euler-raw"; ++i) {
        row[static_cast<std::size_t>(i)] = static_cast<float>(angles(0, i));
      }
      rows.push_back(row);
    }
    if (name == "euler-sincos") {
      // Unnormalised and degenerate (sin, cos) pairs: (0, 0), (0, -1), (tiny, -1), scaled pairs.
      const std::vector<std::pair<float, float>> pairs = {{0, 0}, {0, -1}, {1e-30f, -1}, {-1e-30f, -1},
                                                          {3, 0}, {-3, 0}, {0, 2}, {0.5f, -0.5f},
                                                          {-2e-3f, -7}, {1e6f, 1}};
      for (std::size_t p = 0; p < pairs.size(); ++p) {
        std::vector<float> row = rows[p];
        // Overwrite every sin/cos pair of the row with the case.
        const auto& sc = static_cast<const hr::SinCosEncoding&>(enc);
        for (int i : sc.sincos_indices()) {
          row[static_cast<std::size_t>(sc.encoded_column(i))] = pairs[p].first;
          row[static_cast<std::size_t>(sc.encoded_column(i) + 1)] = pairs[p].second;
        }
        rows.push_back(row);
      }
    }
    return rows;
  }
  // Rotation encodings: exact encodings of the interesting triples, scaled and perturbed copies
  // (a network's output is not a unit quaternion or an orthonormal pair), and degenerate vectors.
  const int k = n / layout.n_joints();
  const std::vector<Eigen::Vector3d> triples = interesting_triples(rng);
  for (std::size_t start = 0; start < triples.size(); start += static_cast<std::size_t>(layout.n_joints())) {
    for (int variant = 0; variant < 3; ++variant) {
      Eigen::MatrixXd angles(1, layout.n_angles());
      for (int j = 0; j < layout.n_joints(); ++j) {
        const Eigen::Vector3d& t = triples[(start + static_cast<std::size_t>(j)) % triples.size()];
        for (int a = 0; a < 3; ++a) angles(0, 3 * j + a) = t[a];
      }
      const Eigen::MatrixXd e = enc.encode(angles);
      std::vector<float> row(static_cast<std::size_t>(n));
      for (int c = 0; c < n; ++c) {
        const double scale = variant == 0 ? 1.0 : (variant == 1 ? 3.5 : 0.01);
        const double noise = variant == 0 ? 0.0 : 0.05 * rng.next();
        row[static_cast<std::size_t>(c)] = static_cast<float>(e(0, c) * scale + noise);
      }
      rows.push_back(row);
    }
  }
  std::vector<std::vector<float>> degenerate;
  if (k == 6) {
    degenerate = {{0, 0, 0, 0, 1, 0},  {0, 0, 0, 0, 0, 0}, {1, 2, 3, 2, 4, 6},   {1, 2, 3, 0, 0, 0},
                  {0, 0, 1, 0, 0, -2}, {1, 0, 0, 1, 0, 0}, {-1, -1, 0.5f, 1, 1, -0.5f}};
  } else {
    degenerate = {{0, 0, 0, 0}, {1e-20f, 0, 0, 0}, {-1, 0, 0, 0}, {0, 0, 0, -2}, {0.5f, 0.5f, 0.5f, 0.5f},
                  {0.70710678f, 0.70710678f, 0, 0}, {-0.70710678f, 0.70710678f, 0, 0}};
  }
  for (const auto& d : degenerate) {
    std::vector<float> row(static_cast<std::size_t>(n));
    for (int c = 0; c < n; ++c) row[static_cast<std::size_t>(c)] = d[static_cast<std::size_t>(c % k)];
    rows.push_back(row);
  }
  return rows;
}

int decode(const std::string& dir) {
  Lcg rng;
  {
    for (const char* name : {"euler-sincos", "euler-raw", "rot6d", "quat"}) {
      hr::TrainedModel m;
      m.layout = hr::HandLayout::from_letters("TIM");
      m.encoding = hr::make_encoding(m.layout, {{"name", name}});
      const int n = m.encoding->n_encoded();
      // The identity scaler: the encoded rows reach the decoder unchanged (z * 1 + 0 is exact).
      m.scaler = hr::StandardScaler(Eigen::RowVectorXd::Zero(n), Eigen::RowVectorXd::Ones(n));
      hr::ModelIo io;
      io.outputs = n;
      io.finger_sizes = m.encoding->finger_sizes();
      m.model = hr::make_model({{"type", "fcnn"}, {"hidden", {4}}, {"between", {"none"}}}, io, 1);
      const std::vector<std::vector<float>> in = cases(*m.encoding, rng);
      std::vector<std::vector<float>> expected;
      std::vector<float> scaled(static_cast<std::size_t>(n));
      for (const auto& row : in) {
        std::vector<float> angles(static_cast<std::size_t>(m.layout.n_angles()));
        m.scaler.inverse_transform_row(row.data(), scaled.data());
        m.encoding->decode_row(scaled.data(), angles.data());
        expected.push_back(angles);
      }
      const std::string base = dir + "/decode-" + name;
      hr::write_file_atomically(base + ".onnx", hr::export_decode_onnx(m).bytes);
      write_csv(base + ".in.csv", in);
      write_csv(base + ".expected.csv", expected);
      std::printf("decode-%s: %zu cases\n", name, in.size());
    }
  }
  return 0;
}

// mirror: the export of --mirror (the noise floor of the mirrored graph's parity).
int perturb(const std::string& model_path, const std::string& out, std::uint64_t seed, bool mirror) {
  hr::TrainedModel m = hr::load_trained_model(model_path);
  Lcg rng(seed);
  for (auto& [name, value] : m.model->named_state()) {
    for (Eigen::Index i = 0; i < value->size(); ++i) {
      value->data()[i] = static_cast<float>(value->data()[i] * (1.0 + 1e-6 * rng.next()));
    }
  }
  hr::OnnxExportOptions o;
  o.mirror = mirror;
  hr::write_file_atomically(out, hr::export_onnx(m, {model_path, "perturbed", 0}, o).bytes);
  return 0;
}

int overflow(const std::string& model_path, const std::string& out) {
  hr::TrainedModel m = hr::load_trained_model(model_path);
  for (auto& [name, value] : m.model->named_state()) {
    if (name != "fc0.weight") continue;
    (*value)(0, 0) = 3e38f;
    (*value)(0, 1) = 3e38f;
    hr::save_trained_model(out, m);
    return 0;
  }
  std::fprintf(stderr, "error: %s has no fc0.weight (not an FCNN)\n", model_path.c_str());
  return 1;
}

// The model marked as an unfinished run's checkpoint ("complete": false), as a killed run leaves it.
int unfinished(const std::string& model_path, const std::string& out) {
  hr::TrainedModel m = hr::load_trained_model(model_path);
  m.training["complete"] = false;
  hr::save_trained_model(out, m);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "";
  try {
    if (cmd == "decode" && argc == 3) return decode(argv[2]);
    if (cmd == "overflow" && argc == 4) return overflow(argv[2], argv[3]);
    if (cmd == "unfinished" && argc == 4) return unfinished(argv[2], argv[3]);
    if (cmd == "perturb" && argc >= 4 && argc <= 6) {
      // perturb MODEL OUT [SEED] [mirror]
      bool mirror = false;
      std::uint64_t seed = 12345;
      for (int k = 4; k < argc; ++k) {
        if (std::string(argv[k]) == "mirror") {
          mirror = true;
        } else {
          seed = std::stoull(argv[k]);
        }
      }
      return perturb(argv[2], argv[3], seed, mirror);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: %s decode OUT_DIR | perturb MODEL.hrm OUT.onnx [SEED] [mirror] | overflow MODEL.hrm OUT.hrm | unfinished MODEL.hrm OUT.hrm\n", argv[0]);
  return 2;
}
