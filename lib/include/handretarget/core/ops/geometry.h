// Row-wise 3-vector ops and geodesic rotation losses for rotation-valued targets.
//
// A [n,3k] tensor holds k 3-vectors per row (columns 3j, 3j+1, 3j+2 are vector j); a [n,k] tensor
// holds one scalar per vector. Ops throw ShapeError naming the op and both shapes. Angles are in
// RADIANS. Conventions (6D order, quaternion order): docs/rotations.md.
//
// The losses take UNSCALED encoded values. A trainer that regresses standardised targets
// un-standardises first: unstandardize(pred, mean, scale) = pred * scale + mean (columnwise).
#pragma once

#include <vector>

#include "handretarget/core/tensor.h"

namespace handretarget {

// x:[n,m] -> [n,cols.size()]   out(:, c) = x(:, cols[c]); an index may repeat (gradients add).
Tensor gather_columns(const Tensor& x, const std::vector<Index>& cols);
// x:[n,3k] -> [n,3k]   each 3-vector divided by max(|v|, eps) (a zero vector stays zero)
Tensor normalize3(const Tensor& x, float eps = 1e-8f);
// a:[n,3k] b:[n,3k] -> [n,3k]   a_j x b_j
Tensor cross3(const Tensor& a, const Tensor& b);
// a:[n,3k] b:[n,3k] -> [n,k]   a_j . b_j
Tensor dot3(const Tensor& a, const Tensor& b);
// x:[n,3k] s:[n,k] -> [n,3k]   s_j * x_j
Tensor scale3(const Tensor& x, const Tensor& s);
// s:[n,3k] c:[n,k] -> [n,k]   atan2(|s_j|, c_j) in [0, pi], radians.
// With s = 2 sin(t) axis and c = 2 cos(t) (any common positive scale) this is the rotation angle t,
// accurate at 0 and pi where acos(c) is not. The angle has a cone kink at s = 0 (it behaves like
// |s|); there the s-gradient is the subgradient 0, and at s = 0, c = 0 every gradient is 0, so
// gradients are finite everywhere.
Tensor atan2_norm3(const Tensor& s, const Tensor& c);

// x:[n,m] mean:[1,m] scale:[1,m] -> [n,m]   x * scale + mean (a StandardScaler's inverse); the
// constants get no gradient.
Tensor unstandardize(const Tensor& x, const RowVector& mean, const RowVector& scale);

// The columns of k rotation matrices per row: c0, c1, c2 each [n,3k], c_i(:, 3j..3j+2) is column i
// of joint j's matrix.
struct RotationColumns {
  Tensor c0, c1, c2;
};

// x:[n,6k] -> columns   Gram-Schmidt (Zhou et al. 2019) per joint on the 6D order
// (R00, R10, R20, R01, R11, R21): b1 = normalize(a1), b2 = normalize(a2 - (b1.a2) b1), b3 = b1 x
// b2.
RotationColumns rot6d_to_matrix_rows(const Tensor& x);
// a, b: columns of the same [n,3k] shape -> [n,k]   the angle of a_j^T b_j, radians in [0, pi],
// as atan2_norm3(sum_i a_i x b_i, sum_i a_i . b_i - 1) (= atan2(2 sin t, 2 cos t)).
Tensor rotation_angle(const RotationColumns& a, const RotationColumns& b);
// p:[n,4k] q:[n,4k] -> [n,k]   angle between quaternion rotations (w, x, y, z per joint), radians
// in [0, pi]; sign- and scale-free (inputs need not be unit). With d = conj(p) q:
// atan2_norm3(2 d.w d.xyz, d.w^2 - |d.xyz|^2) = 2 atan2(|d.xyz|, |d.w|).
Tensor quat_angle(const Tensor& p, const Tensor& q);

// pred:[n,6k] target:[n,6k] -> [1,1]   mean over rows and joints of the geodesic angle (radians)
// between the Gram-Schmidt rotations of pred and target; target gets no gradient.
Tensor geodesic_loss_rot6d(const Tensor& pred, const Tensor& target);
// pred:[n,4k] target:[n,4k] -> [1,1]   mean over rows and joints of quat_angle (radians); target
// gets no gradient. The loss ignores |pred| (it only sees directions): decoding normalises too.
Tensor geodesic_loss_quat(const Tensor& pred, const Tensor& target);

}  // namespace handretarget
