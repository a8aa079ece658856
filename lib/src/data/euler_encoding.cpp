#include "handretarget/data/euler_encoding.h"
#include "handretarget/data/plan_steps.h"

#include <algorithm>
#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/quote.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/rotation.h"

namespace handretarget {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Positions within a finger (0..8) that the published 5-finger list encodes, per TIMRP letter.
const std::vector<int>& published_positions(char letter) {
  static const std::vector<int> kThumb = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  static const std::vector<int> kIndex = {4, 5, 7, 8};
  static const std::vector<int> kMiddle = {7, 8};
  static const std::vector<int> kRingPinky = {7};
  switch (letter) {
    case 'T': return kThumb;
    case 'I': return kIndex;
    case 'M': return kMiddle;
    default: return kRingPinky;
  }
}

void check_cols(const std::string& what, const Eigen::MatrixXd& m, int expected) {
  if (m.cols() != expected) {
    throw ShapeError(what + ": input is [" + std::to_string(m.rows()) + "," + std::to_string(m.cols()) +
                     "], expected [N," + std::to_string(expected) + "]");
  }
}

void check_layout(const char* name, const HandLayout& layout) {
  if (layout.n_angles() == 0) {
    throw ConfigError(std::string("encoding '") + name + "': the hand layout is empty");
  }
}

void reject_unknown_keys(const nlohmann::json& spec, const char* name,
                         std::initializer_list<const char*> allowed) {
  for (const auto& item : spec.items()) {
    // Not a structured binding: clang before 16 cannot capture one in a lambda (P1091).
    const std::string& key = item.key();
    if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; }) ==
        allowed.end()) {
      throw ConfigError(std::string("encoding '") + name + "': unknown key " + quote_excerpt(key));
    }
  }
}

std::vector<int> finger_sizes_for(const HandLayout& layout, const std::vector<char>& is_sincos) {
  std::vector<int> sizes(layout.n_fingers(), kAnglesPerFinger);
  for (int i = 0; i < layout.n_angles(); ++i) {
    if (is_sincos.empty() ? false : is_sincos[i]) ++sizes[layout.finger_of_angle(i)];
  }
  return sizes;
}

}  // namespace

void sincos_degrees(double deg, double& s, double& c) {
  // Reduce to a quadrant first so that multiples of 90 come out exact: sin(pi) in radians is
  // 1.2e-16, not 0, and the sign of that residue decides whether 180 decodes as 180 or -180.
  const double x = wrap_degrees(deg);
  const double q = std::nearbyint(x / 90.0);
  const double r = (x - 90.0 * q) * (kPi / 180.0);
  const double sr = std::sin(r);
  const double cr = std::cos(r);
  switch (((static_cast<int>(q) % 4) + 4) % 4) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr + 0.0; break;
    case 2: s = -sr + 0.0; c = -cr; break;  // + 0.0 turns -0 into +0, so 180 stays 180
    default: s = -cr; c = sr; break;
  }
}

double atan2_degrees(double s, double c) {
  double d = std::atan2(s, c) * (180.0 / kPi);
  if (d <= -180.0) d += 360.0;
  return std::min(d, 180.0);
}

OnnxValue lower_atan2_degrees_onnx(const OnnxValue& s, const OnnxValue& c) {
  OnnxGraph::Scope scope(s.graph(), "atan2_degrees");
  return lower_canonical_degrees_onnx(onnx_atan2(s, c) * static_cast<float>(180.0 / kPi));
}

OnnxValue lower_wrap_degrees_onnx(const OnnxValue& deg) {
  OnnxGraph::Scope scope(deg.graph(), "wrap_degrees");
  // k = ceil((x - 180) / 360) makes x - 360 k land in (-180, 180] up to the rounding of the
  // quotient, which the two selects correct (both are no-ops for |x| <= 180).
  const OnnxValue r = deg - ((deg - 180.0f) / 360.0f).unary("Ceil") * 360.0f;
  const OnnxValue r1 = (r > 180.0f).select(r - 360.0f, r);
  return lower_canonical_degrees_onnx(r1);
}

std::vector<int> default_sincos_indices(const HandLayout& layout) {
  std::vector<int> out;
  for (int f = 0; f < layout.n_fingers(); ++f) {
    for (int p : published_positions(layout.letters()[f])) out.push_back(f * kAnglesPerFinger + p);
  }
  return out;
}

// ---- euler-sincos ----

SinCosEncoding::SinCosEncoding(const HandLayout& layout, std::vector<int> indices)
    : layout_(layout), indices_(std::move(indices)) {
  check_layout("euler-sincos", layout_);
  const int n = layout_.n_angles();
  std::sort(indices_.begin(), indices_.end());
  is_sincos_.assign(n, 0);
  for (std::size_t k = 0; k < indices_.size(); ++k) {
    const int i = indices_[k];
    if (i < 0 || i >= n) {
      throw ConfigError("encoding 'euler-sincos': key 'sincos_indices' has " + std::to_string(i) +
                        ", outside [0, " + std::to_string(n) + ") for layout \"" + layout_.letters() + "\"");
    }
    if (k > 0 && indices_[k - 1] == i) {
      throw ConfigError("encoding 'euler-sincos': key 'sincos_indices' lists " + std::to_string(i) + " twice");
    }
    is_sincos_[i] = 1;
  }
  column_of_.resize(n);
  int col = 0;
  for (int i = 0; i < n; ++i) {
    column_of_[i] = col;
    col += is_sincos_[i] ? 2 : 1;
  }
  n_encoded_ = col;
}

Eigen::MatrixXd SinCosEncoding::encode(const Eigen::MatrixXd& angles_deg) const {
  check_cols("euler-sincos encode", angles_deg, layout_.n_angles());
  Eigen::MatrixXd out(angles_deg.rows(), n_encoded_);
  for (int i = 0; i < layout_.n_angles(); ++i) {
    const int c = column_of_[i];
    for (Eigen::Index r = 0; r < angles_deg.rows(); ++r) {
      if (is_sincos_[i]) {
        sincos_degrees(angles_deg(r, i), out(r, c), out(r, c + 1));
      } else {
        out(r, c) = wrap_degrees(angles_deg(r, i));
      }
    }
  }
  return out;
}

Eigen::MatrixXd SinCosEncoding::decode(const Eigen::MatrixXd& encoded) const {
  check_cols("euler-sincos decode", encoded, n_encoded_);
  Eigen::MatrixXd out(encoded.rows(), layout_.n_angles());
  for (int i = 0; i < layout_.n_angles(); ++i) {
    const int c = column_of_[i];
    for (Eigen::Index r = 0; r < encoded.rows(); ++r) {
      out(r, i) = is_sincos_[i] ? atan2_degrees(encoded(r, c), encoded(r, c + 1))
                                : wrap_degrees(encoded(r, c));
    }
  }
  return out;
}

void SinCosEncoding::decode_row(const float* enc, float* angles_out) const {
  for (int i = 0; i < layout_.n_angles(); ++i) {
    const int c = column_of_[i];
    // In double, then to float: wrap_degrees(float) catches a -179.99999999 that rounds to -180.
    const double d = is_sincos_[i] ? atan2_degrees(enc[c], enc[c + 1]) : wrap_degrees(double{enc[c]});
    angles_out[i] = wrap_degrees(static_cast<float>(d));
  }
}

OnnxValue SinCosEncoding::lower_decode_onnx(const OnnxValue& encoded) const {
  OnnxGraph::Scope scope(encoded.graph(), "decode_euler_sincos");
  std::vector<std::int64_t> sin_cols, cos_cols, raw_cols, order;  // order: angle of each decoded column
  for (int i = 0; i < layout_.n_angles(); ++i) {
    if (is_sincos_[i]) {
      sin_cols.push_back(column_of_[i]);
      cos_cols.push_back(column_of_[i] + 1);
      order.push_back(i);
    }
  }
  for (int i = 0; i < layout_.n_angles(); ++i) {
    if (!is_sincos_[i]) {
      raw_cols.push_back(column_of_[i]);
      order.push_back(i);
    }
  }
  std::vector<OnnxValue> parts;
  if (!sin_cols.empty()) {
    parts.push_back(lower_atan2_degrees_onnx(encoded.take(1, sin_cols), encoded.take(1, cos_cols)));
  }
  if (!raw_cols.empty()) parts.push_back(lower_wrap_degrees_onnx(encoded.take(1, raw_cols)));
  // Decoded column k holds angle order[k]; gather column position_of[i] for angle i.
  std::vector<std::int64_t> position_of(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) position_of[static_cast<std::size_t>(order[k])] = static_cast<std::int64_t>(k);
  return onnx_concat(parts, 1).take(1, position_of);
}

PlanValue SinCosEncoding::lower_decode_plan(PlanBuilder& b, const PlanValue& encoded) const {
  return b.kernel(encoded, make_degrees_from_sincos_kernel(column_of_, std::vector<int>(is_sincos_.begin(), is_sincos_.end()),
                                                           n_encoded_));
}

std::vector<int> SinCosEncoding::finger_sizes() const { return finger_sizes_for(layout_, is_sincos_); }

std::vector<std::string> SinCosEncoding::column_names() const {
  std::vector<std::string> out;
  out.reserve(n_encoded_);
  for (int i = 0; i < layout_.n_angles(); ++i) {
    const std::string a = layout_.angle_column(i);
    if (is_sincos_[i]) {
      out.push_back(a + ".sin");
      out.push_back(a + ".cos");
    } else {
      out.push_back(a);
    }
  }
  return out;
}

nlohmann::json SinCosEncoding::to_json() const {
  return {{"name", name()}, {"sincos_indices", indices_}};
}

Eigen::RowVectorXd SinCosEncoding::published_loss_weights(double sin_weight) const {
  Eigen::RowVectorXd w = Eigen::RowVectorXd::Ones(n_encoded_);
  for (int i : indices_) w(column_of_[i]) = sin_weight;
  return w;
}

std::unique_ptr<TargetEncoding> make_sincos_encoding(const HandLayout& layout, const nlohmann::json& spec) {
  reject_unknown_keys(spec, "euler-sincos", {"name", "sincos_indices"});
  check_layout("euler-sincos", layout);
  const auto it = spec.find("sincos_indices");
  if (it == spec.end() || it->is_null()) {
    return std::make_unique<SinCosEncoding>(layout, default_sincos_indices(layout));
  }
  if (!it->is_array()) {
    throw ConfigError("encoding 'euler-sincos': key 'sincos_indices' must be an array of angle indices");
  }
  std::vector<int> indices;
  for (const auto& v : *it) {
    if (!v.is_number_integer()) {
      throw ConfigError("encoding 'euler-sincos': key 'sincos_indices' has " + json_excerpt(v) +
                        ", expected integers");
    }
    const long long i = v.get<long long>();
    if (i < 0 || i >= layout.n_angles()) {
      throw ConfigError("encoding 'euler-sincos': key 'sincos_indices' has " + std::to_string(i) +
                        ", outside [0, " + std::to_string(layout.n_angles()) + ") for layout \"" +
                        layout.letters() + "\"");
    }
    indices.push_back(static_cast<int>(i));
  }
  return std::make_unique<SinCosEncoding>(layout, std::move(indices));
}

// ---- euler-raw ----

Eigen::MatrixXd RawEulerEncoding::encode(const Eigen::MatrixXd& angles_deg) const {
  check_cols("euler-raw encode", angles_deg, layout_.n_angles());
  return angles_deg.unaryExpr([](double a) { return wrap_degrees(a); });
}

Eigen::MatrixXd RawEulerEncoding::decode(const Eigen::MatrixXd& encoded) const {
  check_cols("euler-raw decode", encoded, layout_.n_angles());
  return encoded.unaryExpr([](double a) { return wrap_degrees(a); });
}

void RawEulerEncoding::decode_row(const float* enc, float* angles_out) const {
  for (int i = 0; i < layout_.n_angles(); ++i) angles_out[i] = wrap_degrees(enc[i]);
}

OnnxValue RawEulerEncoding::lower_decode_onnx(const OnnxValue& encoded) const {
  OnnxGraph::Scope scope(encoded.graph(), "decode_euler_raw");
  return lower_wrap_degrees_onnx(encoded);
}

PlanValue RawEulerEncoding::lower_decode_plan(PlanBuilder& b, const PlanValue& encoded) const {
  return b.kernel(encoded, make_wrap_degrees_kernel(layout_.n_angles()));
}

std::vector<int> RawEulerEncoding::finger_sizes() const { return finger_sizes_for(layout_, {}); }

std::vector<std::string> RawEulerEncoding::column_names() const { return layout_.angle_columns(); }

std::unique_ptr<TargetEncoding> make_raw_encoding(const HandLayout& layout, const nlohmann::json& spec) {
  reject_unknown_keys(spec, "euler-raw", {"name"});
  check_layout("euler-raw", layout);
  return std::make_unique<RawEulerEncoding>(layout);
}

}  // namespace handretarget
