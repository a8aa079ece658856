// Target encodings: how joint angles (degrees) become the regression targets and back.
//
// An encoding maps a row of the layout's n_angles Euler angles to n_encoded() numbers and back.
// Encoded columns are grouped by finger, contiguous and in layout order (finger_sizes() gives
// each finger's count), so per-finger heads can slice them. Decoding always returns canonical
// angles in degrees in (-180, 180]. New encodings (e.g. rotation-valued ones) implement this
// interface and register in make_encoding(); the model file stores to_json().
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/core/inference_plan.h"
#include "handretarget/core/onnx_graph.h"
#include "handretarget/core/tensor.h"
#include "handretarget/data/hand_layout.h"

namespace handretarget {

class TargetEncoding {
 public:
  virtual ~TargetEncoding() = default;
  virtual std::string name() const = 0;
  virtual const HandLayout& layout() const = 0;
  virtual int n_encoded() const = 0;
  // Learn data-dependent parameters (e.g. a reference quaternion) from training angles [N, n_angles].
  virtual void fit(const Eigen::MatrixXd& angles_deg) { (void)angles_deg; }
  // angles_deg:[N, n_angles] -> [N, n_encoded]
  virtual Eigen::MatrixXd encode(const Eigen::MatrixXd& angles_deg) const = 0;
  // encoded:[N, n_encoded] -> [N, n_angles], degrees in (-180, 180]
  virtual Eigen::MatrixXd decode(const Eigen::MatrixXd& encoded) const = 0;
  // One row, no allocation: the predictor's hot path. enc has n_encoded(), out n_angles() floats.
  virtual void decode_row(const float* enc, float* angles_out) const = 0;
  // decode_row as ONNX nodes (the exported graph's last step): encoded:[N, n_encoded] float ->
  // [N, n_angles] degrees in (-180, 180], the same canonical values up to float rounding. The
  // default throws ConfigError naming the encoding.
  virtual OnnxValue lower_decode_onnx(const OnnxValue& encoded) const;
  // decode_row as a plan step (data/plan_steps.h; the serialised plan's last step): encoded,
  // n_encoded() floats -> [1, n_angles] degrees, bit for bit decode_row's. The default throws
  // ConfigError naming the encoding.
  virtual PlanValue lower_decode_plan(PlanBuilder& b, const PlanValue& encoded) const;
  // Encoded columns per finger, in layout order; they sum to n_encoded().
  virtual std::vector<int> finger_sizes() const = 0;
  // A name per encoded column, e.g. "Joint1Tx.sin", for reports.
  virtual std::vector<std::string> column_names() const = 0;
  // The differentiable geodesic loss between the rotations this encoding's rows stand for:
  // pred, target [n, n_encoded] (un-standardised) -> [1,1], the mean geodesic angle in radians
  // over rows and joints. Null for an encoding whose rows are not rotations (the Euler
  // encodings: docs/rotations.md says why there is no such loss for them).
  using GeodesicLoss = Tensor (*)(const Tensor& pred, const Tensor& target);
  virtual GeodesicLoss geodesic_loss() const { return nullptr; }
  virtual nlohmann::json to_json() const = 0;
};

// Builds an encoding from its JSON spec {"name": "...", ...} (a config's "encoding" or the model
// file's). ConfigError naming the key for an unknown name or a bad field.
std::unique_ptr<TargetEncoding> make_encoding(const HandLayout& layout, const nlohmann::json& spec);

// Whether the registered encoding of that name (as configs and TargetEncoding::name() give it)
// has a geodesic loss; false for a name that is not registered. For a config, before any data.
bool encoding_has_geodesic_loss(const std::string& encoding_name);

}  // namespace handretarget
