#include "handretarget/data/skeleton.h"

#include <algorithm>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/shape.h"
#include "handretarget/data/rotation.h"

namespace handretarget {
namespace {

// Buchholz, Armstrong & Goldstein, "Anthropometric data for describing the kinematics of the
// human hand", Ergonomics 35(3), 1992, Table 2: segment length / hand length. Thumb: metacarpal,
// proximal, distal; fingers: proximal, middle, distal phalanx.
constexpr double kSegmentRatio[kSkeletonFingers][kJointsPerFinger] = {
    {0.251, 0.196, 0.158}, {0.265, 0.143, 0.097}, {0.277, 0.170, 0.108},
    {0.259, 0.165, 0.107}, {0.206, 0.117, 0.093}};
// The same table's metacarpal ratios of the four fingers: wrist-to-knuckle distance along +Y.
constexpr double kMetacarpalRatio[kSkeletonFingers] = {0.0, 0.374, 0.373, 0.336, 0.295};
// Knuckles across the palm (+Z towards the thumb), mm: ~18 mm apart over an 85 mm palm breadth;
// the thumb's entry is its carpometacarpal joint.
constexpr double kKnuckleZ[kSkeletonFingers] = {30.0, 24.0, 5.0, -13.0, -29.0};

const char* const kLetters = "TIMRP";

Eigen::Vector3d bone_direction(const Eigen::VectorXd& a, int first) {
  return unity_euler_to_matrix(Eigen::Vector3d{a(first), a(first + 1), a(first + 2)}) * kBoneAxis;
}

nlohmann::json vec_json(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

}  // namespace

HandSkeleton HandSkeleton::adult() {
  HandSkeleton s;
  const double l = s.hand_length_mm;
  for (int f = 0; f < kSkeletonFingers; ++f) {
    for (int k = 0; k < kJointsPerFinger; ++k) s.bone_mm[f][k] = kSegmentRatio[f][k] * l;
    s.knuckle_mm[f] = {0.0, kMetacarpalRatio[f] * l, kKnuckleZ[f]};
  }
  // The thumb's metacarpal starts at its carpometacarpal joint: radial of the index metacarpal,
  // palmar of the knuckle line, near the wrist (an estimate: docs/skeleton.md).
  s.knuckle_mm[0] = {-20.0, 15.0, kKnuckleZ[0]};
  // Palm: 24 mm thick around the knuckle line, from the wrist to the lowest knuckle (the pinky's),
  // and a capsule radius beyond the outer knuckles.
  s.palm_min_mm = {-12.0, 0.0, kKnuckleZ[4] - 8.0};
  s.palm_max_mm = {12.0, s.knuckle_mm[4].y(), kKnuckleZ[1] + 8.0};
  return s;
}

nlohmann::json HandSkeleton::to_json() const {
  nlohmann::json bones = nlohmann::json::array(), knuckles = nlohmann::json::array();
  for (int f = 0; f < kSkeletonFingers; ++f) {
    bones.push_back(bone_mm[f]);
    knuckles.push_back(vec_json(knuckle_mm[f]));
  }
  return {{"hand_length_mm", hand_length_mm}, {"bone_axis", vec_json(kBoneAxis)},
          {"bone_mm", bones},                 {"knuckle_mm", knuckles},
          {"capsule_radius_mm", capsule_radius_mm}, {"palm_min_mm", vec_json(palm_min_mm)},
          {"palm_max_mm", vec_json(palm_max_mm)}};
}

std::vector<int> skeleton_fingers(const HandLayout& layout) {
  std::vector<int> out;
  for (char c : layout.letters()) out.push_back(static_cast<int>(std::string(kLetters).find(c)));
  return out;
}

std::array<int, kSkeletonFingers> skeleton_angle_sources(const HandLayout& layout) {
  std::array<int, kSkeletonFingers> source{-1, -1, -1, -1, -1};
  const std::vector<int> fingers = skeleton_fingers(layout);
  for (std::size_t i = 0; i < fingers.size(); ++i) {
    source[static_cast<std::size_t>(fingers[i])] = static_cast<int>(i) * kAnglesPerFinger;
  }
  // Missing middle, ring or pinky: the nearest present one of the three (middle first).
  for (int f : {2, 3, 4}) {
    if (source[f] >= 0) continue;
    for (int g : {f - 1, f + 1, f - 2, f + 2}) {
      if (g >= 2 && g <= 4 && source[g] >= 0) {
        source[f] = source[g];
        break;
      }
    }
  }
  return source;
}

HandPose forward_kinematics(const HandSkeleton& s, const HandLayout& layout, const Eigen::VectorXd& angles_deg) {
  if (angles_deg.size() != layout.n_angles()) {
    throw_shape_error("forward_kinematics", "angles", Shape{1, angles_deg.size()}, "layout",
                      Shape{1, layout.n_angles()}, "one row of the layout's angle columns");
  }
  const std::array<int, kSkeletonFingers> source = skeleton_angle_sources(layout);
  HandPose pose;
  for (int f = 0; f < kSkeletonFingers; ++f) {
    Eigen::Vector3d p = s.knuckle_mm[f];
    for (int k = 0; k < kJointsPerFinger; ++k) {
      const Eigen::Vector3d dir =
          source[f] >= 0 ? bone_direction(angles_deg, source[f] + kAnglesPerJoint * k) : kBoneAxis;
      p += s.bone_mm[f][k] * dir;
      pose.joint[f][k] = p;
    }
  }
  return pose;
}

Eigen::MatrixXd joint_position_errors_mm(const HandSkeleton& s, const HandLayout& layout, const Eigen::MatrixXd& a_deg,
                                         const Eigen::MatrixXd& b_deg) {
  const Shape sa{a_deg.rows(), a_deg.cols()}, sb{b_deg.rows(), b_deg.cols()};
  if (sa != sb || a_deg.cols() != layout.n_angles()) {
    throw_shape_error(
        "joint_position_errors_mm", "a", sa, "b", sb,
        ("both must be [N," + std::to_string(layout.n_angles()) + "] (the layout's angle count)").c_str());
  }
  const std::vector<int> fingers = skeleton_fingers(layout);
  Eigen::MatrixXd out(a_deg.rows(), layout.n_joints());
  for (Index i = 0; i < a_deg.rows(); ++i) {
    const HandPose pa = forward_kinematics(s, layout, a_deg.row(i).transpose());
    const HandPose pb = forward_kinematics(s, layout, b_deg.row(i).transpose());
    for (std::size_t fi = 0; fi < fingers.size(); ++fi) {
      const auto f = static_cast<std::size_t>(fingers[fi]);
      for (std::size_t k = 0; k < kJointsPerFinger; ++k) {
        out(i, static_cast<Index>(fi * kJointsPerFinger + k)) = (pa.joint[f][k] - pb.joint[f][k]).norm();
      }
    }
  }
  return out;
}

double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                        const Eigen::Vector3d& q1) {
  // Closest points of two segments (Ericson, Real-Time Collision Detection, 5.1.9), with the
  // degenerate (zero-length) cases handled by clamping.
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-18;
  double sp = 0.0, tq = 0.0;
  if (a <= kTiny && e <= kTiny) return r.norm();
  if (a <= kTiny) {
    tq = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      sp = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      sp = denom > kTiny * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      tq = (b * sp + f) / e;
      if (tq < 0.0) {
        tq = 0.0;
        sp = std::clamp(-c / a, 0.0, 1.0);
      } else if (tq > 1.0) {
        tq = 1.0;
        sp = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + sp * d1) - (q0 + tq * d2)).norm();
}

Implausibility implausibility(const HandSkeleton& s, const HandLayout& layout, const HandPose& pose) {
  Implausibility out;
  const std::vector<int> fingers = skeleton_fingers(layout);
  for (int f : fingers) {
    const Eigen::Vector3d& t = pose.fingertip(f);
    if ((t.array() > s.palm_min_mm.array()).all() && (t.array() < s.palm_max_mm.array()).all()) {
      out.fingertip_in_palm = true;
    }
  }
  const double touch = 2.0 * s.capsule_radius_mm;
  for (std::size_t i = 0; i + 1 < fingers.size(); ++i) {
    const auto f = static_cast<std::size_t>(fingers[i]), g = static_cast<std::size_t>(fingers[i + 1]);
    if (g != f + 1) continue;
    for (std::size_t k = 0; k < kJointsPerFinger && !out.fingers_intersect; ++k) {
      const Eigen::Vector3d& p0 = k == 0 ? s.knuckle_mm[f] : pose.joint[f][k - 1];
      for (std::size_t m = 0; m < kJointsPerFinger; ++m) {
        const Eigen::Vector3d& q0 = m == 0 ? s.knuckle_mm[g] : pose.joint[g][m - 1];
        if (segment_distance(p0, pose.joint[f][k], q0, pose.joint[g][m]) < touch) {
          out.fingers_intersect = true;
          break;
        }
      }
    }
  }
  return out;
}

}  // namespace handretarget
