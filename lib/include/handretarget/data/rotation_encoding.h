// Rotation-valued target encodings: each joint's Unity Euler triple becomes a 6D rotation
// ("rot6d") or a hemisphere-fixed unit quaternion ("quat"). Conventions: data/rotation.h and
// docs/rotations.md.
//
// "rot6d"  6 columns per joint, the first two columns of R = Ry Rx Rz in the order
//          R00, R10, R20, R01, R11, R21; 18 per finger. Decoded by Gram-Schmidt (Zhou et al.,
//          CVPR 2019): b1 = a1/|a1|, b2 = normalise(a2 - (b1.a2) b1), b3 = b1 x b2. Degenerate
//          input falls back to fixed axes: |a1| < 1e-12 gives b1 = e_x; |a2 - (b1.a2) b1| <=
//          1e-12 |a2| gives b2 = the unit axis least aligned with b1, orthogonalised. NaN
//          propagates. Spec: {"name": "rot6d"}.
// "quat"   4 columns per joint, (w, x, y, z) of q = qy qx qz; 12 per finger. ref_j being the
//          joint's reference quaternion, the sign is the one with q . ref_j > 0, so q and -q never
//          both occur; ties (|q . ref_j| <= 1e-12 |q| |ref_j|: a rotation 180 deg from ref_j) take
//          the sign that makes q's first component with |c| > 1e-12 positive.
//          fit() sets ref_j to the principal eigenvector of sum_i q_i q_i^T over the training rows
//          (Markley's sign-free average), its sign fixed so that its first component with
//          |c| > 1e-12 is positive (w >= 0 in practice). Before fit() every ref_j is the identity
//          (1, 0, 0, 0). Decoded by normalising; a zero vector (|q| < 1e-15) decodes to the
//          identity rotation; NaN propagates. Spec: {"name": "quat", "reference": [[w, x, y, z],
//          ...] one per joint} (reference optional: identity). to_json() writes the fitted
//          reference.
//
// Both decode to canonical Unity triples (data/rotation.h), degrees in (-180, 180], x in [-90, 90].
// decode_row computes in double and allocates nothing. Float32 accuracy (tests/data/
// rotation_encoding_test.cpp): decode_row of a float-rounded encoding is within 1e-4 deg
// (geodesic) of the encoded rotation.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>

#include "handretarget/data/encoding.h"
#include "handretarget/data/hand_layout.h"

namespace handretarget {

// spec: {"name": "rot6d"} or {"name": "quat", ["reference": ...]}. ConfigError naming the key for
// an unknown name, an unknown key, or a malformed reference (wrong count, not 4 numbers, zero).
// make_encoding() calls this for the names "rot6d" and "quat".
std::unique_ptr<TargetEncoding> make_rotation_encoding(const HandLayout& layout,
                                                       const nlohmann::json& spec);

}  // namespace handretarget
