// The Euler-angle target encodings: "euler-sincos" (the published method) and "euler-raw".
//
// euler-sincos: the angles listed in sincos_indices become (sin, cos) in place, at their
// position, so columns stay grouped by finger; the others pass through in degrees. Decoding uses
// atan2 and returns degrees in (-180, 180]; a (0, 0) pair decodes to 0.
// euler-raw: the layout's angles unchanged, in degrees (the paper's "joints" experiment);
// decoding wraps into (-180, 180].
// Both throw ShapeError when a matrix has the wrong number of columns, ConfigError for a bad spec.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/data/encoding.h"
#include "handretarget/data/hand_layout.h"

namespace handretarget {

// The published sin/cos angle indices for a layout. 45 angles (TIMRP): 0-8, 13, 14, 16, 17, 25,
// 26, 34, 43; 27 angles (TIM): 0-8, 13, 14, 16, 17, 25, 26. Any other layout gets the same rule
// that produces both lists: all 9 thumb angles, and per other finger the same positions within
// the finger as in the 5-finger list (index 4,5,7,8 = Joint2Iy, Joint2Iz, Joint3Iy, Joint3Iz;
// middle 7,8; ring 7; pinky 7), chosen by finger identity, not by position in the layout.
std::vector<int> default_sincos_indices(const HandLayout& layout);

class SinCosEncoding : public TargetEncoding {
 public:
  // indices: angle indices to encode as (sin, cos); any order, no duplicates, each < n_angles.
  SinCosEncoding(const HandLayout& layout, std::vector<int> indices);

  std::string name() const override { return "euler-sincos"; }
  const HandLayout& layout() const override { return layout_; }
  int n_encoded() const override { return n_encoded_; }
  Eigen::MatrixXd encode(const Eigen::MatrixXd& angles_deg) const override;
  Eigen::MatrixXd decode(const Eigen::MatrixXd& encoded) const override;
  void decode_row(const float* enc, float* angles_out) const override;
  // Gathers the sin, cos and degree columns, decodes each group at once and gathers the
  // angles back into layout order.
  OnnxValue lower_decode_onnx(const OnnxValue& encoded) const override;
  PlanValue lower_decode_plan(PlanBuilder& b, const PlanValue& encoded) const override;
  std::vector<int> finger_sizes() const override;
  std::vector<std::string> column_names() const override;
  nlohmann::json to_json() const override;

  // Sorted angle indices that are sin/cos encoded.
  const std::vector<int>& sincos_indices() const { return indices_; }
  // First encoded column of angle i (its sin column if encoded).
  int encoded_column(int angle) const { return column_of_[angle]; }
  // Per-column weights of the published weighted MSE: sin_weight on every sin column, 1 on
  // cos and raw-degree columns. [1, n_encoded]
  Eigen::RowVectorXd published_loss_weights(double sin_weight = 2.0) const;

 private:
  HandLayout layout_;
  std::vector<int> indices_;
  std::vector<char> is_sincos_;  // per angle
  std::vector<int> column_of_;   // per angle
  int n_encoded_ = 0;
};

class RawEulerEncoding : public TargetEncoding {
 public:
  explicit RawEulerEncoding(const HandLayout& layout) : layout_(layout) {}

  std::string name() const override { return "euler-raw"; }
  const HandLayout& layout() const override { return layout_; }
  int n_encoded() const override { return layout_.n_angles(); }
  Eigen::MatrixXd encode(const Eigen::MatrixXd& angles_deg) const override;
  Eigen::MatrixXd decode(const Eigen::MatrixXd& encoded) const override;
  void decode_row(const float* enc, float* angles_out) const override;
  OnnxValue lower_decode_onnx(const OnnxValue& encoded) const override;
  PlanValue lower_decode_plan(PlanBuilder& b, const PlanValue& encoded) const override;
  std::vector<int> finger_sizes() const override;
  std::vector<std::string> column_names() const override;
  nlohmann::json to_json() const override { return {{"name", name()}}; }

 private:
  HandLayout layout_;
};

// Registry factories (see make_encoding). spec: {"name": "euler-sincos", "sincos_indices": [...]}
// (indices optional: default_sincos_indices) and {"name": "euler-raw"}; ConfigError naming the
// key for an unknown key or a bad value.
std::unique_ptr<TargetEncoding> make_sincos_encoding(const HandLayout& layout, const nlohmann::json& spec);
std::unique_ptr<TargetEncoding> make_raw_encoding(const HandLayout& layout, const nlohmann::json& spec);

// sin and cos of an angle in degrees, exact at multiples of 90 (so 180 gives (0, -1) and
// decodes back to 180, not -180).
void sincos_degrees(double deg, double& s, double& c);
// atan2 in degrees, in (-180, 180].
double atan2_degrees(double s, double c);
// ONNX lowerings, elementwise in float: atan2_degrees, and wrap_degrees (data/csv.h) as
// x - 360 ceil((x - 180) / 360) with a final correction into (-180, 180] (exact to float rounding
// of the subtraction; ONNX's Mod would do, but Ceil is the more widely implemented operator).
OnnxValue lower_atan2_degrees_onnx(const OnnxValue& s, const OnnxValue& c);
OnnxValue lower_wrap_degrees_onnx(const OnnxValue& deg);

}  // namespace handretarget
