#include "handretarget/data/rotation_encoding.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"
#include "handretarget/data/rotation.h"

namespace handretarget {
namespace {

// The float32 guarantee of decode_row: the rotation of its output is within this many degrees of
// the rotation that was encoded (in double) and then rounded to float. Rounding the encoding costs
// ~1e-7 rad and rounding the three output angles ~1e-5 deg each; measured worst is ~2e-5 deg.
constexpr double kFloatDecodeBoundDeg = 1e-4;
// encode -> decode in double: the gimbal-lock rule's 2e-7 rad (1.15e-5 deg), rounding elsewhere.
constexpr double kDoubleDecodeBoundDeg = 1.2e-5;

nlohmann::json spec(const char* name) { return {{"name", name}}; }

// Angle rows: uniform triples, with about a third of the joints near (or at) x = +-90.
Eigen::MatrixXd random_angles(Rng& rng, Index rows, int n_angles) {
  Eigen::MatrixXd a(rows, n_angles);
  for (Index i = 0; i < rows; ++i) {
    for (int j = 0; j < n_angles / 3; ++j) {
      double x = rng.uniform(-180, 180);
      const double pick = rng.uniform();
      if (pick < 0.25) {
        x = (rng.uniform() < 0.5 ? 90.0 : -90.0) +
            (rng.uniform() < 0.5 ? 1 : -1) * std::pow(10.0, -rng.uniform(0.0, 9.0));
      } else if (pick < 0.3) {
        x = rng.uniform() < 0.5 ? 90.0 : -90.0;
      }
      a(i, 3 * j) = x;
      a(i, 3 * j + 1) = rng.uniform(-180, 180);
      a(i, 3 * j + 2) = rng.uniform(-180, 180);
    }
  }
  return a;
}

double max_joint_error(const HandLayout& layout, const Eigen::MatrixXd& a,
                       const Eigen::MatrixXd& b) {
  return joint_geodesic_errors_deg(layout, a, b).maxCoeff();
}

void check_canonical(const Eigen::MatrixXd& angles) {
  for (Index i = 0; i < angles.rows(); ++i) {
    for (Index c = 0; c < angles.cols(); ++c) {
      const double v = angles(i, c);
      CHECK(v > -180.0);
      CHECK(v <= 180.0);
      if (c % 3 == 0) CHECK(std::abs(v) <= 90.0);
    }
  }
}

// Rounds the encoding to float, decodes every row with decode_row, returns the angles as double.
Eigen::MatrixXd decode_rows_float(const TargetEncoding& enc, const Eigen::MatrixXd& encoded) {
  std::vector<float> in(enc.n_encoded()), out(enc.layout().n_angles());
  Eigen::MatrixXd angles(encoded.rows(), enc.layout().n_angles());
  for (Index i = 0; i < encoded.rows(); ++i) {
    for (int c = 0; c < enc.n_encoded(); ++c) in[c] = static_cast<float>(encoded(i, c));
    enc.decode_row(in.data(), out.data());
    for (int c = 0; c < enc.layout().n_angles(); ++c) {
      CHECK(out[c] > -180.0f);
      CHECK(out[c] <= 180.0f);
      angles(i, c) = out[c];
    }
  }
  return angles;
}

TEST_CASE("rot6d: layout, column order and names", "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("TIM");
  const auto enc = make_rotation_encoding(layout, spec("rot6d"));
  CHECK(enc->name() == "rot6d");
  CHECK(enc->n_encoded() == 54);
  CHECK(enc->finger_sizes() == std::vector<int>{18, 18, 18});
  const auto names = enc->column_names();
  REQUIRE(names.size() == 54);
  CHECK(names[0] == layout.joint_name(0) + ".R00");
  CHECK(names[5] == layout.joint_name(0) + ".R21");
  CHECK(names[6] == layout.joint_name(1) + ".R00");

  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(1, 27);
  a(0, 3) = 30.0;
  a(0, 4) = -45.0;
  a(0, 5) = 120.0;
  const Eigen::MatrixXd e = enc->encode(a);
  const Eigen::Matrix3d r = unity_euler_to_matrix({30.0, -45.0, 120.0});
  for (int c = 0; c < 3; ++c) {
    // the same product, to rounding (a native build may contract it into FMAs differently)
    CHECK(e(0, 6 + c) == Approx(r(c, 0)).margin(1e-14));
    CHECK(e(0, 9 + c) == Approx(r(c, 1)).margin(1e-14));
  }
  CHECK(e(0, 0) == 1.0);  // identity joint 0: columns e_x, e_y
  CHECK(e(0, 4) == 1.0);
  CHECK_THROWS_AS(enc->encode(Eigen::MatrixXd::Zero(1, 26)), ShapeError);
  CHECK_THROWS_AS(enc->decode(Eigen::MatrixXd::Zero(1, 36)), ShapeError);
}

TEST_CASE("rotation encodings: encode -> decode is the identity on rotations", "[rotation]") {
  Rng rng(21);
  for (const char* name : {"rot6d", "quat"}) {
    for (const char* letters : {"TIM", "TIMRP"}) {
      const HandLayout layout = HandLayout::from_letters(letters);
      const auto enc = make_rotation_encoding(layout, spec(name));
      const Eigen::MatrixXd angles = random_angles(rng, 300, layout.n_angles());
      enc->fit(angles);
      const Eigen::MatrixXd encoded = enc->encode(angles);
      REQUIRE(encoded.cols() == enc->n_encoded());

      const Eigen::MatrixXd decoded = enc->decode(encoded);
      check_canonical(decoded);
      const double err = max_joint_error(layout, angles, decoded);

      const Eigen::MatrixXd decoded_f = decode_rows_float(*enc, encoded);
      const double err_f = max_joint_error(layout, angles, decoded_f);
      INFO(name << " " << letters << ": double " << err << " deg, float32 decode_row " << err_f
                << " deg");
      CHECK(err < kDoubleDecodeBoundDeg);
      CHECK(err_f < kFloatDecodeBoundDeg);
      // decode_row and decode agree up to float rounding of the triple.
      CHECK(max_joint_error(layout, decoded, decoded_f) < kFloatDecodeBoundDeg);
    }
  }
}

TEST_CASE("rotation encodings: canonical triples away from the lock come back exactly",
          "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("TIM");
  Rng rng(5);
  Eigen::MatrixXd a(50, 27);
  for (Index i = 0; i < a.size(); ++i) a.data()[i] = rng.uniform(-180, 180);
  for (Index i = 0; i < a.rows(); ++i) {
    for (int j = 0; j < 9; ++j) a(i, 3 * j) = rng.uniform(-85, 85);
  }
  for (const char* name : {"rot6d", "quat"}) {
    const auto enc = make_rotation_encoding(layout, spec(name));
    enc->fit(a);
    const Eigen::MatrixXd d = enc->decode(enc->encode(a));
    CHECK((d - a).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("rot6d: Gram-Schmidt decodes unnormalised and degenerate input", "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("T");
  const auto enc = make_rotation_encoding(layout, spec("rot6d"));
  Eigen::MatrixXd a(1, 9);
  a << 20, -30, 40, 70, 100, -120, -45, 10, 170;
  Eigen::MatrixXd e = enc->encode(a);
  // Scale a1, and add some of a1 to a2: the Gram-Schmidt rotation is unchanged.
  for (int j = 0; j < 3; ++j) {
    for (int c = 0; c < 3; ++c) {
      e(0, 6 * j + 3 + c) = 2.0 * e(0, 6 * j + 3 + c) + 0.7 * e(0, 6 * j + c);
      e(0, 6 * j + c) *= 3.5;
    }
  }
  CHECK(max_joint_error(layout, a, enc->decode(e)) < 1e-9);

  // Zeros decode to the identity; a2 parallel to a1 still gives a finite rotation.
  CHECK(enc->decode(Eigen::MatrixXd::Zero(1, 18)).cwiseAbs().maxCoeff() == 0.0);
  Eigen::MatrixXd par = Eigen::MatrixXd::Zero(1, 18);
  par(0, 0) = 1.0;
  par(0, 3) = 2.0;
  const Eigen::MatrixXd d = enc->decode(par);
  CHECK(d.allFinite());
}

TEST_CASE("quat: reference hemisphere keeps a cluster on one side, deterministically",
          "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("T");
  Rng rng(9);
  // Joint 0 straddles y = +-180 (raw quaternions flip sign there), joint 1 sits near a generic
  // rotation, joint 2 near the identity.
  Eigen::MatrixXd a(400, 9);
  for (Index i = 0; i < a.rows(); ++i) {
    a(i, 0) = rng.uniform(-15, 15);
    a(i, 1) = wrap_deg(180.0 + rng.uniform(-20, 20));
    a(i, 2) = rng.uniform(-15, 15);
    a(i, 3) = 40 + rng.uniform(-20, 20);
    a(i, 4) = -120 + rng.uniform(-20, 20);
    a(i, 5) = 60 + rng.uniform(-20, 20);
    a(i, 6) = rng.uniform(-10, 10);
    a(i, 7) = rng.uniform(-10, 10);
    a(i, 8) = rng.uniform(-10, 10);
  }
  const auto enc = make_rotation_encoding(layout, spec("quat"));
  enc->fit(a);
  const nlohmann::json js = enc->to_json();
  REQUIRE(js.at("reference").size() == 3);
  const Eigen::MatrixXd e = enc->encode(a);

  int raw_flips = 0;
  for (int j = 0; j < 3; ++j) {
    const auto& r = js.at("reference")[j];
    const Quat ref{r[0].get<double>(), r[1].get<double>(), r[2].get<double>(), r[3].get<double>()};
    CHECK(std::abs(ref.norm() - 1.0) < 1e-12);
    CHECK(ref.w > 0.0);  // first component positive
    double max_chord = 0.0;
    for (Index i = 0; i < e.rows(); ++i) {
      const Quat q{e(i, 4 * j), e(i, 4 * j + 1), e(i, 4 * j + 2), e(i, 4 * j + 3)};
      CHECK(q.dot(ref) > 0.5);  // every rotation is within ~120 deg of the reference
      const Quat raw = unity_euler_to_quat({a(i, 3 * j), a(i, 3 * j + 1), a(i, 3 * j + 2)});
      raw_flips += raw.dot(q) < 0;
      const Quat q0{e(0, 4 * j), e(0, 4 * j + 1), e(0, 4 * j + 2), e(0, 4 * j + 3)};
      max_chord =
          std::max(max_chord, std::sqrt((q.w - q0.w) * (q.w - q0.w) + (q.x - q0.x) * (q.x - q0.x) +
                                        (q.y - q0.y) * (q.y - q0.y) + (q.z - q0.z) * (q.z - q0.z)));
    }
    // One hemisphere: the cluster spans well under 120 deg (chord 1); a sign flip gives ~2.
    CHECK(max_chord < 1.0);
  }
  CHECK(raw_flips > 50);  // the y = +-180 joint really needed the sign fix

  // Deterministic: refitting, and fitting on the rows in reverse order, give the same numbers.
  const auto enc2 = make_rotation_encoding(layout, spec("quat"));
  enc2->fit(a.colwise().reverse());
  const Eigen::MatrixXd e2 = enc2->encode(a);
  CHECK((e2 - e).cwiseAbs().maxCoeff() < 1e-12);
  enc->fit(a);
  CHECK(enc->encode(a) == e);
}

TEST_CASE("quat: ties on the hemisphere boundary and zero vectors", "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("T");
  const auto enc = make_rotation_encoding(layout, spec("quat"));  // identity references
  // (180, 0, 0) and (-180, 0, 0) are the same rotation, 180 deg from the identity reference; their
  // raw quaternions are (~0, +-1, 0, 0). Both must encode the same way.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2, 9);
  a(0, 0) = 180.0;
  a(1, 0) = -180.0;
  const Eigen::MatrixXd e = enc->encode(a);
  CHECK(e(0, 1) == Approx(1.0));
  CHECK(e(1, 1) == Approx(1.0));
  // A zero vector decodes to the identity, in both paths.
  CHECK(enc->decode(Eigen::MatrixXd::Zero(1, 12)).cwiseAbs().maxCoeff() == 0.0);
  std::vector<float> zeros(12, 0.0f), out(9, 1.0f);
  enc->decode_row(zeros.data(), out.data());
  for (float v : out) CHECK(v == 0.0f);
  // Unnormalised quaternions decode like their direction.
  Eigen::MatrixXd big = enc->encode(a.row(0)) * 7.0;
  CHECK(max_joint_error(layout, a.row(0), enc->decode(big)) < 1e-9);
}

TEST_CASE("rotation encodings: to_json -> make_rotation_encoding round trip", "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("TIM");
  Rng rng(13);
  const Eigen::MatrixXd a = random_angles(rng, 100, 27);
  for (const char* name : {"rot6d", "quat"}) {
    const auto enc = make_rotation_encoding(layout, spec(name));
    enc->fit(a);
    const nlohmann::json js = enc->to_json();
    CHECK(js.at("name") == name);
    // Through text, as a model file stores it.
    const auto back = make_rotation_encoding(layout, nlohmann::json::parse(js.dump()));
    CHECK(back->to_json() == js);
    CHECK(back->encode(a) == enc->encode(a));
    CHECK(back->n_encoded() == enc->n_encoded());
  }
}

TEST_CASE("rotation encodings: bad specs name the key", "[rotation]") {
  const HandLayout layout = HandLayout::from_letters("TI");
  using nlohmann::json;
  const json bad[] = {
      json{{"name", "rot7d"}},
      json{{"name", "rot6d"}, {"scale", 2}},
      json{{"name", "quat"}, {"refrence", json::array()}},
      json{{"name", "quat"}, {"reference", json::array({json::array({1, 0, 0, 0})})}},
      json{{"name", "quat"}, {"reference", json(6, json::array({1, 0, 0}))}},
      json{{"name", "quat"}, {"reference", json(6, json::array({0, 0, 0, 0}))}},
      json{{"name", "quat"}, {"reference", json(6, json::array({"1", 0, 0, 0}))}},
      json{{"nam", "quat"}},
      json::array(),
  };
  for (const json& s : bad) {
    INFO(s.dump());
    CHECK_THROWS_AS(make_rotation_encoding(layout, s), ConfigError);
  }
  try {
    make_rotation_encoding(layout, json{{"name", "quat"}, {"refrence", 1}});
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("'refrence'") != std::string::npos);
  }
  CHECK_NOTHROW(make_rotation_encoding(
      layout, json{{"name", "quat"}, {"reference", json(6, json::array({0.5, 0.5, 0.5, 0.5}))}}));
  const auto enc = make_rotation_encoding(layout, spec("quat"));
  CHECK_THROWS_AS(enc->fit(Eigen::MatrixXd::Zero(0, 18)), ShapeError);
  CHECK_THROWS_AS(enc->fit(Eigen::MatrixXd::Zero(3, 17)), ShapeError);
}

}  // namespace
}  // namespace handretarget
