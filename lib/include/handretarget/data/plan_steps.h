// The plan step kinds of the data layer (PlanKernel, core/inference_plan.h): what turns a
// network's outputs into angles, as steps of the serialised plan (docs/model-format.md,
// "Plan section"). Each computes exactly what the predictor's row functions compute
// (StandardScaler::inverse_transform_row, Pca::inverse_transform_row, each encoding's
// decode_row), with the same roundings, so a plan with them answers bit for bit as Predictor.
//
//   scale_shift_f64        y_i = float(double(x_i) * mul_i + add_i); mul, add: JSON arrays
//                          of doubles (the scaler's inverse)
//   combine_rows           y_j = shift_j + sum over c = 0.. of x_c * rows[c, j], in float, c
//                          ascending; blobs rows [k, d], shift [1, d] (the inverse PCA)
//   degrees_from_sincos    angle i from column column[i]: sincos[i] 1: atan2(x_c, x_c+1) in
//                          degrees, in double; 0: the column's degrees wrapped in double;
//                          then float, wrapped to (-180, 180] (euler-sincos)
//   wrap_degrees           y_i = x_i wrapped to (-180, 180] (euler-raw)
//   rot6d_to_euler /       per joint j, x[k j .. k j + k): the rotation (Gram-Schmidt of two
//   quat_to_euler          columns, k = 6, or a normalised quaternion w x y z, k = 4) -> its
//                          Unity Euler triple in degrees (rot6d, quat)
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "handretarget/core/plan_program.h"
#include "handretarget/data/scaler.h"

namespace handretarget {

std::shared_ptr<const PlanKernel> make_scale_shift_f64_kernel(Eigen::VectorXd scale, Eigen::VectorXd shift);
std::shared_ptr<const PlanKernel> make_combine_rows_kernel(Matrix rows, Eigen::VectorXf shift);
// column: per angle its first encoded column; mode: per angle 1 (sin, cos pair) or 0 (degrees),
// the step's "sincos" field.
std::shared_ptr<const PlanKernel> make_degrees_from_sincos_kernel(std::vector<int> column, std::vector<int> mode,
                                                                   int n_encoded);
std::shared_ptr<const PlanKernel> make_wrap_degrees_kernel(int n);
// kind "rot6d_to_euler" or "quat_to_euler" (data/rotation_encoding.cpp).
std::shared_ptr<const PlanKernel> make_joint_rotation_kernel(const std::string& kind, int joints);

// The scaler's inverse as a plan step.
PlanValue lower_scaler_inverse_plan(PlanBuilder& b, const PlanValue& z, const StandardScaler& scaler);

// The reader of these kinds for read_plan (nullptr for any other kind).
std::shared_ptr<const PlanKernel> read_data_plan_kernel(const std::string& kind, const PlanStepReader& step);

}  // namespace handretarget
