// The hand skeleton: bone lengths, knuckle positions and forward kinematics from logged angles to
// joint and fingertip positions in millimetres, in the palm's frame. docs/skeleton.md has the
// sources, the derivation of the bone axis from the recordings and pictures.
//
// The palm frame is the frame the logger's angles are relative to (Unity's palm transform,
// left-handed like all of Unity): +Y from the wrist towards the fingers, -X out of the palm
// (the side a fist closes on), +Z towards the thumb. Origin at the wrist.
//
// Each logged triple is a bone's rotation relative to the palm (not to its parent bone), so a
// bone's direction is R(e) * kBoneAxis whatever the bones before it do. Bone k of finger f starts
// where bone k-1 ends (bone 0 at the finger's knuckle) and has length bone_mm[f][k]. For the
// thumb the three bones are metacarpal, proximal and distal phalanx (Rigify thumb.01..03); for
// the fingers proximal, middle and distal phalanx (the metacarpals are inside the palm).
//
// Fingers a layout lacks are posed like the nearest one it has among the middle, ring and pinky
// (the Weart glove has three thimbles and its SDK drives ring and pinky from the middle finger),
// else straight (the identity rotation). They are drawn, never measured: the errors and
// plausibility figures cover the layout's fingers only.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/data/hand_layout.h"

namespace handretarget {

inline constexpr int kSkeletonFingers = 5;  // T, I, M, R, P

// A bone points along +Y of its own frame (derived from the recordings, docs/skeleton.md).
inline const Eigen::Vector3d kBoneAxis{0.0, 1.0, 0.0};

struct HandSkeleton {
  double hand_length_mm = 190.0;
  std::array<std::array<double, kJointsPerFinger>, kSkeletonFingers> bone_mm{};  // T, I, M, R, P
  std::array<Eigen::Vector3d, kSkeletonFingers> knuckle_mm{};  // where bone 0 starts
  // Capsule radius per bone for the intersection test: the incompressible core of a finger,
  // not its skin, so fingers that merely touch do not count.
  double capsule_radius_mm = 5.0;
  // The palm as a box in the palm frame; a fingertip strictly inside it is inside the palm.
  Eigen::Vector3d palm_min_mm{0.0, 0.0, 0.0};
  Eigen::Vector3d palm_max_mm{0.0, 0.0, 0.0};

  // Buchholz, Armstrong & Goldstein (1992) segment lengths for a 190 mm hand; knuckles and palm
  // as docs/skeleton.md lists.
  static HandSkeleton adult();
  Eigen::Vector3d palm_centre_mm() const { return 0.5 * (palm_min_mm + palm_max_mm); }
  // {"hand_length_mm", "bone_axis", "bone_mm": [[...] x5], "knuckle_mm", "capsule_radius_mm",
  //  "palm_min_mm", "palm_max_mm"}: what the viewer page computes its own kinematics from.
  nlohmann::json to_json() const;
};

// Joint positions of one pose: joint[f][k] is the far end of bone k of finger f (T, I, M, R, P,
// whatever the layout); joint[f][2] is the fingertip. Millimetres, palm frame.
struct HandPose {
  std::array<std::array<Eigen::Vector3d, kJointsPerFinger>, kSkeletonFingers> joint{};
  const Eigen::Vector3d& fingertip(int f) const { return joint[static_cast<std::size_t>(f)][2]; }
};

// Index in TIMRP of each layout finger, e.g. "TIM" -> {0, 1, 2}, "IM" -> {1, 2}.
std::vector<int> skeleton_fingers(const HandLayout& layout);

// Where each skeleton finger's (T, I, M, R, P) 9 angles start in a row of the layout's columns:
// the finger's own, else (middle, ring, pinky) the nearest present one of those three, middle
// first; -1 (straight, the identity rotation) when there is none.
std::array<int, kSkeletonFingers> skeleton_angle_sources(const HandLayout& layout);

// angles_deg: layout.n_angles() degrees in the layout's column order. ShapeError otherwise.
HandPose forward_kinematics(const HandSkeleton& s, const HandLayout& layout, const Eigen::VectorXd& angles_deg);

// a_deg, b_deg: [N, n_angles] -> [N, n_joints] distance (mm) between the same joint's position
// in both poses, the layout's joints in layout order (joint 3k+2 of a finger is its fingertip).
// ShapeError if a shape differs from [N, n_angles].
Eigen::MatrixXd joint_position_errors_mm(const HandSkeleton& s, const HandLayout& layout, const Eigen::MatrixXd& a_deg,
                                         const Eigen::MatrixXd& b_deg);

// Why a pose is physically impossible, or neither.
struct Implausibility {
  bool fingertip_in_palm = false;   // a layout finger's tip strictly inside the palm box
  bool fingers_intersect = false;   // two adjacent layout fingers' bone capsules overlap
  bool any() const { return fingertip_in_palm || fingers_intersect; }
};
// Adjacent pairs are consecutive in TIMRP (thumb-index, index-middle, ...), both in the layout.
Implausibility implausibility(const HandSkeleton& s, const HandLayout& layout, const HandPose& pose);

// Distance between segments [p0, p1] and [q0, q1] (closest points, clamped to the segments).
double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                        const Eigen::Vector3d& q1);

}  // namespace handretarget
