// The rigs made from our skeleton (rig.h standard_rig): the joints of OpenXR's hand-tracking
// extension, Unity XR Hands and the VRM 1.0 humanoid, placed at our skeleton's flat open hand.
#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/rig/rig.h"

namespace handretarget {
namespace {

// A point of our skeleton, in the left hand's palm frame (mm).
enum class Anchor { kWrist, kPalm, kMetacarpal, kBone0, kBone1, kBone2, kTip };

struct Spec {
  std::string name, parent;
  int finger = -1;  // TIMRP
  Anchor anchor = Anchor::kWrist;
  std::string drive;
};

Eigen::Vector3d anchor_mm(const HandSkeleton& s, int f, Anchor a) {
  const auto uf = static_cast<std::size_t>(f < 0 ? 0 : f);
  switch (a) {
    case Anchor::kWrist: return Eigen::Vector3d::Zero();
    case Anchor::kPalm: return {0.0, 0.5 * s.knuckle_mm[2].y(), s.knuckle_mm[2].z()};  // mid middle metacarpal
    case Anchor::kMetacarpal: return {0.0, 0.0, s.knuckle_mm[uf].z()};  // its base, on the wrist line
    case Anchor::kBone0: return s.knuckle_mm[uf];
    case Anchor::kBone1: return s.knuckle_mm[uf] + Eigen::Vector3d(0.0, s.bone_mm[uf][0], 0.0);
    case Anchor::kBone2: return s.knuckle_mm[uf] + Eigen::Vector3d(0.0, s.bone_mm[uf][0] + s.bone_mm[uf][1], 0.0);
    case Anchor::kTip:
      return s.knuckle_mm[uf] + Eigen::Vector3d(0.0, s.bone_mm[uf][0] + s.bone_mm[uf][1] + s.bone_mm[uf][2], 0.0);
  }
  return Eigen::Vector3d::Zero();
}

const char* const kTitles[kSkeletonFingers] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};

std::string drive_of(int f, int k) { return driving_joint_name(f * kJointsPerFinger + k); }

// OpenXR (XR_HAND_JOINT_*_EXT) and XR Hands (XRHandJointID) share the joint set: wrist, palm, a
// thumb of metacarpal, proximal, distal, tip; fingers of metacarpal, proximal, intermediate,
// distal, tip. openxr lists the palm first, XR Hands the wrist.
std::vector<Spec> xr_joints(bool openxr) {
  const char* const fingers_xr[] = {"THUMB", "INDEX", "MIDDLE", "RING", "LITTLE"};
  const char* const fingers_unity[] = {"Thumb", "Index", "Middle", "Ring", "Little"};
  const auto nm = [&](const std::string& part_xr, const std::string& part_unity, int f) {
    if (openxr) return "XR_HAND_JOINT_" + (f >= 0 ? std::string(fingers_xr[f]) + "_" : "") + part_xr + "_EXT";
    return (f >= 0 ? std::string(fingers_unity[f]) : "") + part_unity;
  };
  std::vector<Spec> out;
  const std::string wrist = nm("WRIST", "Wrist", -1);
  const Spec palm{nm("PALM", "Palm", -1), wrist, -1, Anchor::kPalm, "palm"};
  if (openxr) out.push_back(palm);
  out.push_back({wrist, "", -1, Anchor::kWrist, "palm"});
  if (!openxr) out.push_back(palm);
  for (int f = 0; f < kSkeletonFingers; ++f) {
    std::string parent = wrist;
    const auto add = [&](const std::string& x, const std::string& u, Anchor a, const std::string& drive) {
      out.push_back({nm(x, u, f), parent, f, a, drive});
      parent = out.back().name;
    };
    if (f == 0) {
      add("METACARPAL", "Metacarpal", Anchor::kBone0, drive_of(0, 0));
      add("PROXIMAL", "Proximal", Anchor::kBone1, drive_of(0, 1));
      add("DISTAL", "Distal", Anchor::kBone2, drive_of(0, 2));
    } else {
      add("METACARPAL", "Metacarpal", Anchor::kMetacarpal, "palm");
      add("PROXIMAL", "Proximal", Anchor::kBone0, drive_of(f, 0));
      add("INTERMEDIATE", "Intermediate", Anchor::kBone1, drive_of(f, 1));
      add("DISTAL", "Distal", Anchor::kBone2, drive_of(f, 2));
    }
    add("TIP", "Tip", Anchor::kTip, "parent");
  }
  return out;
}

// VRM 1.0 humanoid: hand, thumb metacarpal / proximal / distal, fingers proximal / intermediate /
// distal; no metacarpals, no tips.
std::vector<Spec> vrm1_joints(HandSide side) {
  const std::string s = side_name(side);
  const char* const fingers[] = {"Thumb", "Index", "Middle", "Ring", "Little"};
  std::vector<Spec> out;
  const std::string hand = s + "Hand";
  out.push_back({hand, "", -1, Anchor::kWrist, "palm"});
  for (int f = 0; f < kSkeletonFingers; ++f) {
    const char* const parts_thumb[] = {"Metacarpal", "Proximal", "Distal"};
    const char* const parts_finger[] = {"Proximal", "Intermediate", "Distal"};
    std::string parent = hand;
    for (int k = 0; k < kJointsPerFinger; ++k) {
      const Anchor a = k == 0 ? Anchor::kBone0 : k == 1 ? Anchor::kBone1 : Anchor::kBone2;
      out.push_back({s + fingers[f] + (f == 0 ? parts_thumb[k] : parts_finger[k]), parent, f, a, drive_of(f, k)});
      parent = out.back().name;
    }
  }
  return out;
}

// Our own skeleton: a joint at the start of each of our bones, named like the bone's angles
// ("Index01" starts the index's proximal phalanx), and a tip.
std::vector<Spec> skeleton_joints() {
  std::vector<Spec> out;
  out.push_back({"Wrist", "", -1, Anchor::kWrist, "palm"});
  for (int f = 0; f < kSkeletonFingers; ++f) {
    std::string parent = "Wrist";
    for (int k = 0; k < kJointsPerFinger; ++k) {
      const Anchor a = k == 0 ? Anchor::kBone0 : k == 1 ? Anchor::kBone1 : Anchor::kBone2;
      out.push_back({drive_of(f, k), parent, f, a, drive_of(f, k)});
      parent = out.back().name;
    }
    out.push_back({std::string(kTitles[f]) + "Tip", parent, f, Anchor::kTip, "parent"});
  }
  return out;
}

double tidy(double v) { return std::round(v * 1e9) / 1e9 + 0.0; }

}  // namespace

const std::vector<std::string>& standard_rig_kinds() {
  static const std::vector<std::string> kinds = {"openxr", "xr-hands", "vrm1", "skeleton"};
  return kinds;
}

Rig standard_rig(const std::string& kind, HandSide side, const HandSkeleton& skeleton) {
  Rig rig;
  rig.name = kind + "-" + side_name(side);
  const double t = side == HandSide::kLeft ? 1.0 : -1.0;  // the thumb's (or the fingers') sign
  std::vector<Spec> specs;
  if (kind == "openxr") {
    rig.description = "OpenXR XR_EXT_hand_tracking joints in the extension's order: right-handed, metres, each "
                      "joint's -Z along its bone away from the wrist, +Y out of the back of the hand; rest pose our "
                      "flat open hand (docs/rigs.md)";
    rig.handedness = "right";
    rig.metres_per_unit = 1.0;
    rig.bone_axis = "-Z";
    rig.back = {0, 1, 0};
    rig.fingers = {0, 0, -1};
    rig.thumb = {t, 0, 0};
    specs = xr_joints(true);
  } else if (kind == "xr-hands") {
    rig.description = "Unity XR Hands joints in XRHandJointID order: Unity's left-handed space, metres, each joint's "
                      "+Z along its bone, +Y out of the back of the hand; rest pose our flat open hand (docs/rigs.md)";
    rig.handedness = "left";
    rig.metres_per_unit = 1.0;
    rig.bone_axis = "+Z";
    rig.back = {0, 1, 0};
    rig.fingers = {0, 0, 1};
    rig.thumb = {t, 0, 0};
    specs = xr_joints(false);
  } else if (kind == "vrm1") {
    rig.description = "VRM 1.0 humanoid hand and finger bones in the normalized pose (glTF right-handed, metres, the "
                      "avatar facing +Z, every bone's rotation the identity; the hand palm down, fingers along +-X); "
                      "rest pose our flat open hand (docs/rigs.md)";
    rig.handedness = "right";
    rig.metres_per_unit = 1.0;
    rig.bone_axis = side == HandSide::kLeft ? "+X" : "-X";
    rig.back = {0, 1, 0};
    rig.fingers = {t, 0, 0};
    rig.thumb = {0, 0, 1};
    specs = vrm1_joints(side);
  } else if (kind == "skeleton") {
    rig.description = "our own skeleton (docs/skeleton.md): the palm frame, millimetres, a joint at the start of each "
                      "bone";
    rig.handedness = "left";
    rig.metres_per_unit = 0.001;
    rig.bone_axis = "+Y";
    rig.back = {t, 0, 0};
    rig.fingers = {0, 1, 0};
    rig.thumb = {0, 0, 1};
    specs = skeleton_joints();
  } else {
    std::string list;
    for (const auto& k : standard_rig_kinds()) list += (list.empty() ? "" : ", ") + k;
    throw ConfigError("standard rig '" + kind + "': expected one of " + list);
  }
  rig.side = side;
  // A point of the left hand's palm frame (back, fingers, thumb components) in rig units.
  const double per_mm = 1e-3 / rig.metres_per_unit;
  const auto place = [&](const Eigen::Vector3d& mm) -> Eigen::Vector3d {
    return per_mm * (mm.x() * rig.back + mm.y() * rig.fingers + mm.z() * rig.thumb);
  };
  std::vector<Eigen::Vector3d> at;
  for (const Spec& s : specs) {
    RigJoint j;
    j.name = s.name;
    j.drive = s.drive == "palm" ? RigDrive::kPalm : s.drive == "parent" ? RigDrive::kParent : RigDrive::kJoint;
    j.source = j.drive == RigDrive::kJoint ? driving_joint_index(s.drive) : -1;
    at.push_back(place(anchor_mm(skeleton, s.finger, s.anchor)));
    rig.joints.push_back(j);
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].parent.empty()) continue;
    for (std::size_t k = 0; k < specs.size(); ++k) {
      if (specs[k].name == specs[i].parent) rig.joints[i].parent = static_cast<int>(k);
    }
    // Every bind rotation is the identity, so a local translation is the difference of positions.
    const Eigen::Vector3d d = at[i] - at[static_cast<std::size_t>(rig.joints[i].parent)];
    rig.joints[i].translation = {tidy(d.x()), tidy(d.y()), tidy(d.z())};
  }
  finish_rig(rig, "standard rig " + rig.name);
  return rig;
}

}  // namespace handretarget
