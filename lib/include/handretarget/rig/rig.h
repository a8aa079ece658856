// A hand rig as data: the target joints of some other hand (OpenXR, Unity XR Hands, the WebXR
// generic hand, a VRM avatar, a user's skinned mesh), their bind pose and conventions, and which
// of our 15 joints drives each; applying it maps one row of our angles to that rig's pose.
// docs/rigs.md has the file format (schema: rigs/rig.schema.json) and the maths.
//
// The maths in short. Our angles are each bone's rotation R_j relative to the palm, in the palm
// frame of a left hand (data/skeleton.h: +X back of the hand, +Y along the fingers, +Z the thumb's
// side). A right-hand rig takes them mirrored (mirror_quat, docs/rotations.md). The rig's
// palm_axes give the directions of back, fingers and thumb in the rig root's frame; M maps our
// palm frame (mirrored for a right hand) onto them, and a rotation becomes M R M^T (a proper
// rotation even when M is a reflection, as between Unity's left-handed and glTF's right-handed
// spaces). The reference pose (default: every angle 0, our flat open hand) is the pose that
// equals the rig's bind pose, so a driven joint's rotation relative to the root is
//   G_i = (M R_j M^T) * O_i,   O_i = (M R_j_ref M^T)^-1 * B_i   (B_i its bind rotation, once at load)
// A joint not driven keeps its bind rotation relative to the palm ("palm": wrist, palm,
// metacarpals) or relative to its parent ("parent": tips). Positions are rotation-only: each
// joint sits at its parent's position plus the parent's rotation applied to its bind translation,
// so the rig's bone lengths stay its own.
//
// Throws ConfigError naming the file and the joint for a bad rig file (rig_from_json).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross (quat_rotate)
#include <nlohmann/json.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/data/hand_layout.h"
#include "handretarget/data/rotation.h"
#include "handretarget/data/skeleton.h"

namespace handretarget {

// What a rig file may be at most: 1 MiB (a 26-joint rig is about 8 KiB), 256 joints, names of 128
// bytes.
inline constexpr ReadLimit kRigReadLimit{"a rig file", 1ull << 20, 0};
inline constexpr int kMaxRigJoints = 256;
inline constexpr std::size_t kMaxRigNameBytes = 128;
// |q| - 1 beyond this is "not a unit quaternion" in a rig file (files store 7+ digits).
inline constexpr double kRigUnitTolerance = 1e-5;
// palm_axes must be unit and orthogonal to within this.
inline constexpr double kRigAxisTolerance = 1e-5;

inline constexpr int kDrivingJoints = kSkeletonFingers * kJointsPerFinger;  // our 15 joints

enum class HandSide { kLeft, kRight };

// Every triple 0 (Eigen leaves a default-constructed vector uninitialised).
inline std::array<Eigen::Vector3d, kDrivingJoints> zero_reference() {
  std::array<Eigen::Vector3d, kDrivingJoints> r;
  for (Eigen::Vector3d& e : r) e.setZero();
  return r;
}
const char* side_name(HandSide s);  // "left", "right"

// How a joint's rotation is made.
enum class RigDrive {
  kJoint,   // by one of our 15 joints (RigJoint::source)
  kPalm,    // its bind rotation relative to the palm (root), whatever the pose
  kParent,  // its bind rotation relative to its parent (a fingertip follows its distal bone)
};

struct RigJoint {
  std::string name;
  int parent = -1;                   // index into Rig::joints; -1 for the root
  Quat rotation;                     // bind local rotation (relative to the parent), unit
  Eigen::Vector3d translation{0.0, 0.0, 0.0};  // bind local translation, rig units
  RigDrive drive = RigDrive::kPalm;
  int source = -1;                   // kJoint: 3 * finger (TIMRP) + segment, 0..14
};

struct Rig {
  std::string name;                  // e.g. "openxr-left"
  std::string description;
  HandSide side = HandSide::kLeft;
  std::string handedness = "right";  // of the rig's coordinates: "left" (Unity) or "right" (glTF, OpenXR)
  double metres_per_unit = 1.0;
  std::string bone_axis = "-Z";      // the local axis a bone points along in the rig's convention
  // Directions in the root joint's frame: out of the back of the hand, from the wrist along the
  // fingers, towards the thumb's side. Orthonormal.
  Eigen::Vector3d back{0.0, 1.0, 0.0}, fingers{0.0, 0.0, -1.0}, thumb{1.0, 0.0, 0.0};
  // The Unity Euler triple (degrees) of each of our 15 joints in the pose that equals the bind
  // pose; all 0 (the flat open hand) unless the file says otherwise.
  std::array<Eigen::Vector3d, kDrivingJoints> reference = zero_reference();
  std::vector<RigJoint> joints;      // the file's order: the order of every output

  // Derived at load (finish()): parents before children, and each joint's bind pose relative
  // to the root.
  std::vector<int> order;
  std::vector<Quat> bind_rotation;               // B_i, root frame
  std::vector<Eigen::Vector3d> bind_position;    // root frame, rig units
  std::vector<Quat> rest_offset;                 // O_i (kJoint), else B_i or the local rotation
  Quat palm_map;                                 // m with m q m^-1 = M R M^T (M's proper part)
  int root = -1;

  int n_joints() const { return static_cast<int>(joints.size()); }
};

// One pose of a rig, sized for it by make_pose (apply allocates nothing).
struct RigPose {
  std::vector<Eigen::Vector3d> position;  // relative to the root, in the root's frame, rig units
  std::vector<Quat> rotation;             // relative to the root's frame, unit, w >= 0
  std::vector<Quat> local;                // relative to the parent's (the root: its bind local), w >= 0
};
RigPose make_pose(const Rig& rig);

// The name of our joint k (0..14): "Thumb01" .. "Pinky03" (HandLayout::joint_name's names).
std::string driving_joint_name(int k);
// k for a name, -1 if it is not one.
int driving_joint_index(const std::string& name);

// Strict reading: name is the file, for messages ("rigs/x.json: joint 'index-tip' (joints[9]):
// parent 'index-distl' is not a joint of the rig"). ConfigError for any key unknown, any value
// of the wrong type or range, a cycle, a missing or second root, a missing parent, a joint name
// twice, a rotation that is not unit (or not finite), a drive that is none of ours, axes that
// are not orthonormal or disagree with the side and handedness.
Rig rig_from_json(const nlohmann::json& j, const std::string& name);
// The file: bounded read (kRigReadLimit), parse_json, rig_from_json.
Rig load_rig(const std::string& path);
// The file format (rig_from_json reads back what this writes, to double precision).
nlohmann::json rig_to_json(const Rig& rig);
// The same numbers as rig_to_json, as text with one joint per line.
std::string rig_file_text(const Rig& rig);
// Computes the derived members from the declared ones, checking the structure (ConfigError
// prefixed with name). rig_from_json calls it; a Rig built in code must too.
void finish_rig(Rig& rig, const std::string& name);

// Applies a rig to rows of one layout: the layout's angle columns to the rig's 15 driving joints
// (data/skeleton.h's rule for fingers the layout lacks), then the rig. Copyable, immutable.
class RigApplier {
 public:
  RigApplier(const Rig& rig, const HandLayout& layout);
  // angles_deg: layout.n_angles() Unity Euler degrees (one row). pose from make_pose(rig).
  // Allocates nothing.
  void apply(const double* angles_deg, RigPose& pose) const;
  const Rig& rig() const { return rig_; }
  const HandLayout& layout() const { return layout_; }

 private:
  Rig rig_;
  HandLayout layout_;
  std::array<int, kSkeletonFingers> source_{};
};

// A rig of our own skeleton (HandSkeleton::adult() and the flat open hand as the bind pose)
// under another rig's names and conventions: how the openxr, xr-hands and vrm1 rigs are made.
// kind: "openxr", "xr-hands", "vrm1" or "skeleton" (our palm frame, millimetres, the joints at
// the ends of our bones, for round trips); ConfigError listing them otherwise.
Rig standard_rig(const std::string& kind, HandSide side, const HandSkeleton& skeleton);
const std::vector<std::string>& standard_rig_kinds();

// The rigs built into the library (rigs/*.json at build time): "openxr", "xr-hands",
// "webxr-generic-hand", "vrm1", each "-left" and "-right".
const std::vector<std::string>& shipped_rig_kinds();
// The text of rigs/KIND-SIDE.json as built in; ConfigError listing the kinds if there is none.
std::string shipped_rig_text(const std::string& kind, HandSide side);
// A --rig value: a shipped kind (with side), or a rig file (a value with a '/' or a backslash, or ending
// in ".json"), whose side must then be `side` if `side_given`. ConfigError naming `option`.
Rig resolve_rig(const std::string& value, HandSide side, bool side_given, const std::string& option);

// POSES.csv (docs/rigs.md): a frame column, then per joint in the rig's order either
// <joint>.px,.py,.pz,.qx,.qy,.qz,.qw (kRoot: relative to the root, rig units) or
// <joint>.qx,.qy,.qz,.qw (kLocal: each joint's rotation relative to its parent). Numbers in the
// shortest form that reads back to the same double; '\n' line ends.
enum class PoseForm { kRoot, kLocal };
std::string rig_poses_header(const Rig& rig, PoseForm form);
void append_rig_pose_row(std::string& out, long frame, const RigPose& pose, PoseForm form);
// The whole POSES.csv of angles_deg ([N, layout.n_angles()], the applier's layout), frames 0..N-1.
// ShapeError for another column count.
std::string rig_poses_csv(const RigApplier& applier, const Eigen::MatrixXd& angles_deg, PoseForm form);

// Unit quaternion helpers (rig maths).
inline Quat quat_normalized(const Quat& q) {
  const double n = q.norm();
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}
inline Quat quat_canonical(const Quat& q) { return q.w < 0.0 ? -q : q; }
// v rotated by unit q.
inline Eigen::Vector3d quat_rotate(const Quat& q, const Eigen::Vector3d& v) {
  const Eigen::Vector3d u{q.x, q.y, q.z};
  const Eigen::Vector3d t = 2.0 * u.cross(v);
  return v + q.w * t + u.cross(t);
}

}  // namespace handretarget
