#include <catch2/catch.hpp>

#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/data/encoding.h"
#include "handretarget/data/euler_encoding.h"
#include "handretarget/data/synthetic.h"

using namespace handretarget;
using Catch::Contains;

namespace {

std::unique_ptr<TargetEncoding> sincos(const HandLayout& layout) {
  return make_encoding(layout, {{"name", "euler-sincos"}});
}

double angle_diff(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

}  // namespace

TEST_CASE("encoding: published default sin/cos indices", "[data][encoding]") {
  const std::vector<int> five = {0, 1, 2, 3, 4, 5, 6, 7, 8, 13, 14, 16, 17, 25, 26, 34, 43};
  const std::vector<int> three = {0, 1, 2, 3, 4, 5, 6, 7, 8, 13, 14, 16, 17, 25, 26};
  CHECK(default_sincos_indices(HandLayout::five_fingers()) == five);
  CHECK(default_sincos_indices(HandLayout::from_letters("TIM")) == three);
  // Other layouts: by finger identity.
  CHECK(default_sincos_indices(HandLayout::from_letters("TI")) ==
        std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 13, 14, 16, 17});
  CHECK(default_sincos_indices(HandLayout::from_letters("MP")) == std::vector<int>{7, 8, 16});

  const auto e5 = sincos(HandLayout::five_fingers());
  CHECK(e5->name() == "euler-sincos");
  CHECK(e5->n_encoded() == 62);
  CHECK(e5->finger_sizes() == std::vector<int>{18, 13, 11, 10, 10});
  CHECK(sincos(HandLayout::from_letters("TIM"))->n_encoded() == 42);
}

TEST_CASE("encoding: sin/cos in place, checked by hand", "[data][encoding]") {
  // Layout "T", encode only angles 1 and 2: columns x, y.sin, y.cos, z.sin, z.cos, ...
  const auto e = make_encoding(HandLayout::from_letters("T"), {{"name", "euler-sincos"}, {"sincos_indices", {2, 1}}});
  CHECK(e->n_encoded() == 11);
  CHECK(e->column_names()[0] == "Joint1Tx");
  CHECK(e->column_names()[1] == "Joint1Ty.sin");
  CHECK(e->column_names()[2] == "Joint1Ty.cos");
  CHECK(e->column_names()[4] == "Joint1Tz.cos");
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(1, 9);
  a(0, 0) = 12.5;
  a(0, 1) = 30.0;
  a(0, 2) = -90.0;
  const Eigen::MatrixXd enc = e->encode(a);
  CHECK(enc(0, 0) == 12.5);
  CHECK(enc(0, 1) == Approx(0.5).margin(1e-12));
  CHECK(enc(0, 2) == Approx(0.8660254037844386).margin(1e-12));
  CHECK(enc(0, 3) == -1.0);
  CHECK(enc(0, 4) == 0.0);
  const Eigen::MatrixXd dec = e->decode(enc);
  CHECK(dec(0, 1) == Approx(30.0).margin(1e-12));
  CHECK(dec(0, 2) == Approx(-90.0).margin(1e-12));
}

TEST_CASE("encoding: +-180 wraps decode correctly, 180 stays 180", "[data][encoding]") {
  const auto e = make_encoding(HandLayout::from_letters("T"), {{"name", "euler-sincos"}});
  Eigen::MatrixXd a(4, 9);
  a.setZero();
  a.col(1) << 179.9, -179.9, 180.0, -180.0;
  const Eigen::MatrixXd enc = e->encode(a);
  CHECK(enc(2, 2) == 0.0);   // sin 180 exactly 0, and +0
  CHECK(enc(2, 3) == -1.0);
  const Eigen::MatrixXd dec = e->decode(enc);
  CHECK(dec(0, 1) == Approx(179.9).margin(1e-10));
  CHECK(dec(1, 1) == Approx(-179.9).margin(1e-10));
  CHECK(dec(2, 1) == 180.0);
  CHECK(dec(3, 1) == 180.0);

  CHECK(atan2_degrees(-0.0, -1.0) == 180.0);
  CHECK(atan2_degrees(0.0, 0.0) == 0.0);

  // decode_row in float: a tiny negative sin with cos -1 is -179.99999999, which rounds to
  // -180.0f; it must come out as 180.
  std::vector<float> enc_row(18, 0.0f), out(9);
  for (int i = 0; i < 9; ++i) enc_row[2 * i + 1] = 1.0f;
  enc_row[2] = -1e-10f;
  enc_row[3] = -1.0f;
  e->decode_row(enc_row.data(), out.data());
  CHECK(out[1] == 180.0f);
  CHECK(out[0] == 0.0f);
  enc_row[2] = 0.5f;
  enc_row[3] = 0.8660254f;
  e->decode_row(enc_row.data(), out.data());
  CHECK(out[1] == Approx(30.0f).margin(1e-4));
}

TEST_CASE("encoding: round trip on synthetic rows, both encodings", "[data][encoding]") {
  SynthOptions so;
  so.rows = 200;
  so.seed = 11;
  const Recording rec = synthesize(so);
  for (const char* name : {"euler-sincos", "euler-raw"}) {
    const auto e = make_encoding(rec.layout, {{"name", name}});
    const Eigen::MatrixXd enc = e->encode(rec.angles);
    REQUIRE(enc.cols() == e->n_encoded());
    const Eigen::MatrixXd dec = e->decode(enc);
    const Eigen::MatrixXf encf = enc.cast<float>();
    std::vector<float> row_in(e->n_encoded()), row_out(rec.layout.n_angles());
    double worst = 0.0, worst_f = 0.0;
    for (Eigen::Index r = 0; r < rec.angles.rows(); ++r) {
      for (int c = 0; c < e->n_encoded(); ++c) row_in[c] = encf(r, c);
      e->decode_row(row_in.data(), row_out.data());
      for (Eigen::Index c = 0; c < rec.angles.cols(); ++c) {
        CHECK((dec(r, c) > -180.0 && dec(r, c) <= 180.0));
        CHECK((row_out[c] > -180.0f && row_out[c] <= 180.0f));
        worst = std::max(worst, angle_diff(dec(r, c), rec.angles(r, c)));
        worst_f = std::max(worst_f, angle_diff(row_out[c], rec.angles(r, c)));
      }
    }
    INFO(name);
    CHECK(worst < 1e-9);
    CHECK(worst_f < 1e-3);
  }
}

TEST_CASE("encoding: published loss weights", "[data][encoding]") {
  const SinCosEncoding e(HandLayout::five_fingers(), default_sincos_indices(HandLayout::five_fingers()));
  const Eigen::RowVectorXd w = e.published_loss_weights();
  REQUIRE(w.size() == 62);
  CHECK(w.sum() == 62.0 + 17.0);
  CHECK(w(0) == 2.0);    // Joint1Tx.sin
  CHECK(w(1) == 1.0);    // Joint1Tx.cos
  CHECK(w(18) == 1.0);   // Joint1Ix, raw
  CHECK(w(e.encoded_column(13)) == 2.0);
  CHECK(w(e.encoded_column(13) + 1) == 1.0);
  CHECK(e.published_loss_weights(3.0).sum() == 62.0 + 2.0 * 17.0);
}

TEST_CASE("encoding: raw Euler passes angles through and wraps on decode", "[data][encoding]") {
  const auto e = make_encoding(HandLayout::five_fingers(), {{"name", "euler-raw"}});
  CHECK(e->n_encoded() == 45);
  CHECK(e->finger_sizes() == std::vector<int>(5, 9));
  CHECK(e->column_names()[44] == "Joint3Pz");
  Eigen::MatrixXd a = Eigen::MatrixXd::Constant(1, 45, 10.0);
  CHECK(e->encode(a) == a);
  Eigen::MatrixXd enc = a;
  enc(0, 3) = 190.0;
  enc(0, 4) = -180.0;
  const Eigen::MatrixXd dec = e->decode(enc);
  CHECK(dec(0, 3) == Approx(-170.0));
  CHECK(dec(0, 4) == 180.0);
}

TEST_CASE("encoding: registry, specs and JSON round trip", "[data][encoding]") {
  const HandLayout five = HandLayout::five_fingers();
  CHECK_THROWS_WITH(make_encoding(five, {{"name", "nope"}}), Contains("'nope'") && Contains("'euler-sincos'"));
  CHECK_THROWS_AS(make_encoding(five, {{"name", "nope"}}), ConfigError);
  CHECK_THROWS_WITH(make_encoding(five, nlohmann::json::object()), Contains("'name'"));
  CHECK_THROWS_WITH(make_encoding(five, {{"name", "euler-sincos"}, {"sincos_indices", {1, 1}}}),
                    Contains("sincos_indices") && Contains("twice"));
  CHECK_THROWS_WITH(make_encoding(five, {{"name", "euler-sincos"}, {"sincos_indices", {45}}}),
                    Contains("sincos_indices") && Contains("45"));
  CHECK_THROWS_WITH(make_encoding(five, {{"name", "euler-sincos"}, {"sincos_indices", {"a"}}}),
                    Contains("sincos_indices"));
  CHECK_THROWS_WITH(make_encoding(five, {{"name", "euler-sincos"}, {"sin_idx", {1}}}), Contains("'sin_idx'"));
  CHECK_THROWS_WITH(make_encoding(five, {{"name", "euler-raw"}, {"x", 1}}), Contains("'x'"));

  for (const char* name : {"euler-sincos", "euler-raw"}) {
    const auto e = make_encoding(five, {{"name", name}});
    const auto back = make_encoding(five, nlohmann::json::parse(e->to_json().dump()));
    CHECK(back->name() == e->name());
    CHECK(back->column_names() == e->column_names());
  }
  const auto custom = make_encoding(five, {{"name", "euler-sincos"}, {"sincos_indices", {40, 3}}});
  CHECK(custom->to_json()["sincos_indices"] == nlohmann::json({3, 40}));
  CHECK(custom->n_encoded() == 47);

  CHECK_THROWS_AS(sincos(five)->encode(Eigen::MatrixXd::Zero(2, 44)), ShapeError);
  CHECK_THROWS_AS(sincos(five)->decode(Eigen::MatrixXd::Zero(2, 45)), ShapeError);
}
