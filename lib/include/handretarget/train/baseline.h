// The baseline every model must beat: what the Weart SDK's Unity hand controller does.
//
// Per finger it blends authored poses: open (weight 1 - closure), closed (weight closure) and,
// for the thumb, abducted (weight abduction); ring and pinky follow the middle finger's
// closure. We fit those poses per angle from training data by least squares, circularly: the
// blend is fitted to sin(angle) and cos(angle) separately and the prediction is their atan2.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/data/hand_layout.h"

namespace handretarget {

class SdkBlendBaseline {
 public:
  // inputs:[N, >=4] (the newest frame's 4 glove values first... see below), angles:[N, n_angles].
  // Only columns offset..offset+3 of inputs are used (the newest frame of a window).
  static SdkBlendBaseline fit(const HandLayout& layout, const Eigen::MatrixXd& inputs,
                              const Eigen::MatrixXd& angles, Eigen::Index offset = 0);
  // -> [N, n_angles] degrees in (-180, 180]
  Eigen::MatrixXd predict(const Eigen::MatrixXd& inputs, Eigen::Index offset = 0) const;
  nlohmann::json to_json() const;

 private:
  HandLayout layout_;
  // Per angle: coefficients of [1-c, c, a] for sin and for cos (a only for thumb angles).
  Eigen::MatrixXd sin_coef_;  // [n_angles, 3]
  Eigen::MatrixXd cos_coef_;
};

}  // namespace handretarget
