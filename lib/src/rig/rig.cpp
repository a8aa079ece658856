#include "handretarget/rig/rig.h"

#include <cmath>
#include <Eigen/Dense>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"

namespace handretarget {
namespace {

const char* const kFingerTitles[kSkeletonFingers] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};
const char* const kFormat = "handretarget-rig";
constexpr int kVersion = 1;

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw ConfigError(where + ": " + what); }

std::string joint_where(const std::string& file, const std::string& name, std::size_t i) {
  return file + ": joint '" + name + "' (joints[" + std::to_string(i) + "])";
}

// A JSON array of n finite numbers.
template <int N>
std::array<double, N> numbers(const nlohmann::json& v, const std::string& where, const std::string& key) {
  std::array<double, N> out{};
  if (!v.is_array() || v.size() != static_cast<std::size_t>(N)) {
    fail(where, key + ": expected an array of " + std::to_string(N) + " numbers, got " + json_excerpt(v));
  }
  for (int i = 0; i < N; ++i) {
    const nlohmann::json& e = v[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.get<double>())) {
      fail(where, key + "[" + std::to_string(i) + "]: expected a finite number, got " + json_excerpt(e));
    }
    out[static_cast<std::size_t>(i)] = e.get<double>();
  }
  return out;
}

Eigen::Vector3d vec3(const nlohmann::json& v, const std::string& where, const std::string& key) {
  const auto a = numbers<3>(v, where, key);
  return {a[0], a[1], a[2]};
}

nlohmann::json vec_json(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
// glTF's order: x, y, z, w.
nlohmann::json quat_json(const Quat& q) { return nlohmann::json::array({q.x, q.y, q.z, q.w}); }

Eigen::Matrix3d palm_matrix(const Rig& rig) {
  // Columns: where our palm frame's +X, +Y, +Z go. For a right hand our (mirrored) frame has the
  // back of the hand at -X.
  Eigen::Matrix3d m;
  m.col(0) = rig.side == HandSide::kLeft ? rig.back : Eigen::Vector3d(-rig.back);
  m.col(1) = rig.fingers;
  m.col(2) = rig.thumb;
  return m;
}

// Our joint rotation q (palm frame, left hand) as a rotation in the rig root's frame.
Quat to_rig(const Rig& rig, const Quat& q) {
  const Quat mq = rig.side == HandSide::kLeft ? q : mirror_quat(q);
  return quat_mul(quat_mul(rig.palm_map, mq), rig.palm_map.conjugate());
}

const char* drive_name(const RigJoint& j) {
  switch (j.drive) {
    case RigDrive::kPalm: return "palm";
    case RigDrive::kParent: return "parent";
    case RigDrive::kJoint: break;
  }
  return nullptr;
}

}  // namespace

const char* side_name(HandSide s) { return s == HandSide::kLeft ? "left" : "right"; }

std::string driving_joint_name(int k) {
  return std::string(kFingerTitles[k / kJointsPerFinger]) + "0" + static_cast<char>('1' + k % kJointsPerFinger);
}

int driving_joint_index(const std::string& name) {
  for (int k = 0; k < kDrivingJoints; ++k) {
    if (driving_joint_name(k) == name) return k;
  }
  return -1;
}

RigPose make_pose(const Rig& rig) {
  RigPose p;
  p.position.assign(rig.joints.size(), Eigen::Vector3d::Zero());
  p.rotation.assign(rig.joints.size(), Quat{});
  p.local.assign(rig.joints.size(), Quat{});
  return p;
}

void finish_rig(Rig& rig, const std::string& name) {
  const std::size_t n = rig.joints.size();
  if (n == 0) fail(name, "joints: the rig has no joints");
  if (n > static_cast<std::size_t>(kMaxRigJoints)) {
    fail(name, "joints: " + std::to_string(n) + " joints, more than the limit of " + std::to_string(kMaxRigJoints));
  }
  // Axes: orthonormal, and their orientation says which hand in which coordinates.
  const Eigen::Vector3d* axes[3] = {&rig.back, &rig.fingers, &rig.thumb};
  const char* axis_names[3] = {"back", "fingers", "thumb"};
  for (int a = 0; a < 3; ++a) {
    if (std::abs(axes[a]->norm() - 1.0) > kRigAxisTolerance) {
      fail(name, std::string("palm_axes.") + axis_names[a] + ": not a unit vector (length " +
                     format_number(axes[a]->norm()) + ")");
    }
    for (int b = a + 1; b < 3; ++b) {
      if (std::abs(axes[a]->dot(*axes[b])) > kRigAxisTolerance) {
        fail(name, std::string("palm_axes.") + axis_names[a] + " and " + axis_names[b] + " are not orthogonal (dot " +
                       format_number(axes[a]->dot(*axes[b])) + ")");
      }
    }
  }
  if (rig.handedness != "left" && rig.handedness != "right") {
    fail(name, "coordinates.handedness: expected \"left\" or \"right\", got \"" + rig.handedness + "\"");
  }
  // back . (fingers x thumb) is +1 for a left hand in left-handed coordinates (ours), and flips
  // with either the hand or the coordinates.
  const double det = rig.back.dot(rig.fingers.cross(rig.thumb));
  if ((det > 0.0) != (side_name(rig.side) == rig.handedness)) {
    fail(name, std::string("palm_axes describe a ") + (rig.side == HandSide::kLeft ? "right" : "left") + " hand in " +
                   rig.handedness + "-handed coordinates, but side is \"" + side_name(rig.side) +
                   "\" (swap the thumb axis's sign, or fix side or coordinates.handedness)");
  }
  Eigen::Matrix3d m = palm_matrix(rig);
  if (m.determinant() < 0.0) m = -m;  // M R M^T == (-M) R (-M)^T, and -M is a rotation
  rig.palm_map = matrix_to_quat(m);

  // Names, drives, rotations.
  for (std::size_t i = 0; i < n; ++i) {
    const RigJoint& j = rig.joints[i];
    const std::string where = joint_where(name, j.name, i);
    for (std::size_t k = 0; k < i; ++k) {
      if (rig.joints[k].name == j.name) fail(where, "the name is also joints[" + std::to_string(k) + "]'s");
    }
    const double qn = j.rotation.norm();
    if (!std::isfinite(qn) || std::abs(qn - 1.0) > kRigUnitTolerance) {
      fail(where, "rotation: not a unit quaternion (norm " + format_number(qn) + "; tolerance " +
                      format_number(kRigUnitTolerance) + ")");
    }
    if (!j.translation.allFinite()) fail(where, "translation: not finite");
    if (j.drive == RigDrive::kJoint && (j.source < 0 || j.source >= kDrivingJoints)) {
      fail(where, "drive: not one of our joints");
    }
  }
  // One root; every parent exists; no cycle. Order parents before children.
  rig.root = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const RigJoint& j = rig.joints[i];
    if (j.parent >= static_cast<int>(n)) fail(joint_where(name, j.name, i), "parent index out of range");
    if (j.parent >= 0) continue;
    if (rig.root >= 0) {
      fail(joint_where(name, j.name, i), "a second root (no parent); the first is '" +
                                             rig.joints[static_cast<std::size_t>(rig.root)].name + "'");
    }
    rig.root = static_cast<int>(i);
  }
  if (rig.root < 0) fail(name, "joints: no root (every joint has a parent, so the parents form a cycle)");
  {
    const RigJoint& r = rig.joints[static_cast<std::size_t>(rig.root)];
    if (r.drive != RigDrive::kPalm) {
      fail(joint_where(name, r.name, static_cast<std::size_t>(rig.root)),
           "drive: the root is the palm's frame; its drive must be \"palm\"");
    }
  }
  std::vector<int> state(n, 0);  // 0 unseen, 1 on the current path, 2 ordered
  rig.order.clear();
  std::vector<int> path;
  for (std::size_t s = 0; s < n; ++s) {
    path.clear();
    int i = static_cast<int>(s);
    while (i >= 0 && state[static_cast<std::size_t>(i)] == 0) {
      state[static_cast<std::size_t>(i)] = 1;
      path.push_back(i);
      i = rig.joints[static_cast<std::size_t>(i)].parent;
    }
    if (i >= 0 && state[static_cast<std::size_t>(i)] == 1) {
      const RigJoint& j = rig.joints[static_cast<std::size_t>(i)];
      fail(joint_where(name, j.name, static_cast<std::size_t>(i)), "its parents form a cycle back to it");
    }
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      state[static_cast<std::size_t>(*it)] = 2;
      rig.order.push_back(*it);
    }
  }
  // Bind pose in the root's frame, and the rest offsets.
  rig.bind_rotation.assign(n, Quat{});
  rig.bind_position.assign(n, Eigen::Vector3d::Zero());
  rig.rest_offset.assign(n, Quat{});
  for (int i : rig.order) {
    const RigJoint& j = rig.joints[static_cast<std::size_t>(i)];
    const Quat local = quat_normalized(j.rotation);
    if (j.parent >= 0) {
      const auto p = static_cast<std::size_t>(j.parent);
      rig.bind_rotation[static_cast<std::size_t>(i)] = quat_normalized(quat_mul(rig.bind_rotation[p], local));
      rig.bind_position[static_cast<std::size_t>(i)] =
          rig.bind_position[p] + quat_rotate(rig.bind_rotation[p], j.translation);
    }
    Quat& o = rig.rest_offset[static_cast<std::size_t>(i)];
    switch (j.drive) {
      case RigDrive::kJoint: {
        const Quat ref = to_rig(rig, unity_euler_to_quat(rig.reference[static_cast<std::size_t>(j.source)]));
        o = quat_normalized(quat_mul(ref.conjugate(), rig.bind_rotation[static_cast<std::size_t>(i)]));
        break;
      }
      case RigDrive::kPalm: o = rig.bind_rotation[static_cast<std::size_t>(i)]; break;
      case RigDrive::kParent:
        if (j.parent < 0) fail(joint_where(name, j.name, static_cast<std::size_t>(i)), "drive \"parent\" on the root");
        o = local;
        break;
    }
  }
}

Rig rig_from_json(const nlohmann::json& j, const std::string& name) {
  if (!j.is_object()) fail(name, "expected a JSON object, got " + json_excerpt(j));
  JsonReader r(j, name);
  const std::string format = r.require<std::string>("format");
  if (format != kFormat) fail(name, "format: expected \"" + std::string(kFormat) + "\", got \"" + format + "\"");
  r.require_int<int>("version", kVersion, kVersion);
  Rig rig;
  rig.name = r.require<std::string>("name");
  rig.description = r.get<std::string>("description", "");
  rig.side = r.get_choice("side", "left", {"left", "right"}) == "left" ? HandSide::kLeft : HandSide::kRight;
  {
    JsonReader c = r.child("coordinates");
    rig.handedness = c.get_choice("handedness", "right", {"left", "right"});
    rig.metres_per_unit = c.require_number("metres_per_unit", Range::open(0.0, 1e6));
    rig.bone_axis = c.get_choice("bone_axis", "-Z", {"+X", "-X", "+Y", "-Y", "+Z", "-Z"});
    c.finish();
  }
  {
    const nlohmann::json& a = r.raw("palm_axes");
    if (!a.is_object()) fail(name, "palm_axes: expected an object {back, fingers, thumb}, got " + json_excerpt(a));
    JsonReader ar(a, name + ": palm_axes");
    rig.back = vec3(ar.raw("back"), name, "palm_axes.back");
    rig.fingers = vec3(ar.raw("fingers"), name, "palm_axes.fingers");
    rig.thumb = vec3(ar.raw("thumb"), name, "palm_axes.thumb");
    ar.finish();
  }
  if (r.has("reference_pose")) {
    const nlohmann::json& p = r.raw("reference_pose");
    if (!p.is_object()) fail(name, "reference_pose: expected an object of joint name: [x, y, z], got " + json_excerpt(p));
    for (auto it = p.begin(); it != p.end(); ++it) {
      const int k = driving_joint_index(it.key());
      if (k < 0) {
        fail(name, "reference_pose." + it.key() + ": not one of our joints (Thumb01..Thumb03, Index01.., Middle01.., "
                   "Ring01.., Pinky01..Pinky03)");
      }
      rig.reference[static_cast<std::size_t>(k)] = vec3(it.value(), name, "reference_pose." + it.key());
    }
  }
  const nlohmann::json& joints = r.raw("joints");
  if (!joints.is_array()) fail(name, "joints: expected an array, got " + json_excerpt(joints));
  if (joints.size() > static_cast<std::size_t>(kMaxRigJoints)) {
    fail(name, "joints: " + std::to_string(joints.size()) + " joints, more than the limit of " +
                   std::to_string(kMaxRigJoints));
  }
  r.finish();
  std::vector<std::string> parents;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const nlohmann::json& e = joints[i];
    if (!e.is_object()) fail(name + ": joints[" + std::to_string(i) + "]", "expected an object, got " + json_excerpt(e));
    // Messages name the joint once its name is known (a bad name: by index only).
    const std::string at = e.contains("name") && e["name"].is_string()
                               ? joint_where(name, e["name"].get<std::string>(), i)
                               : name + ": joints[" + std::to_string(i) + "]";
    JsonReader jr(e, at);
    RigJoint jt;
    jt.name = jr.require<std::string>("name");
    if (jt.name.empty() || jt.name.size() > kMaxRigNameBytes) {
      fail(at, "name: expected 1.." + std::to_string(kMaxRigNameBytes) + " bytes, got " + json_excerpt(e["name"]));
    }
    const std::string where = joint_where(name, jt.name, i);
    const nlohmann::json& parent = jr.raw("parent");
    if (parent.is_null()) {
      parents.emplace_back();
    } else if (parent.is_string() && !parent.get<std::string>().empty()) {
      parents.push_back(parent.get<std::string>());
    } else {
      fail(where, "parent: expected a joint's name or null (the root), got " + json_excerpt(parent));
    }
    const auto q = numbers<4>(jr.raw("rotation"), where, "rotation");
    jt.rotation = {q[3], q[0], q[1], q[2]};
    jt.translation = vec3(jr.raw("translation"), where, "translation");
    const std::string drive = jr.require<std::string>("drive");
    if (drive == "palm") {
      jt.drive = RigDrive::kPalm;
    } else if (drive == "parent") {
      jt.drive = RigDrive::kParent;
    } else {
      jt.drive = RigDrive::kJoint;
      jt.source = driving_joint_index(drive);
      if (jt.source < 0) {
        fail(where, "drive: \"" + drive + "\" is none of our joints; expected \"palm\", \"parent\" or one of "
                    "Thumb01..03, Index01..03, Middle01..03, Ring01..03, Pinky01..03");
      }
    }
    jr.finish();
    rig.joints.push_back(std::move(jt));
  }
  // Names first: a parent named twice would otherwise resolve to either.
  for (std::size_t i = 0; i < rig.joints.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (rig.joints[k].name == rig.joints[i].name) {
        fail(joint_where(name, rig.joints[i].name, i), "the name is also joints[" + std::to_string(k) + "]'s");
      }
    }
  }
  for (std::size_t i = 0; i < rig.joints.size(); ++i) {
    if (parents[i].empty()) continue;
    int p = -1;
    for (std::size_t k = 0; k < rig.joints.size(); ++k) {
      if (rig.joints[k].name == parents[i]) p = static_cast<int>(k);
    }
    if (p < 0) fail(joint_where(name, rig.joints[i].name, i), "parent '" + parents[i] + "' is not a joint of the rig");
    if (p == static_cast<int>(i)) fail(joint_where(name, rig.joints[i].name, i), "is its own parent");
    rig.joints[i].parent = p;
  }
  finish_rig(rig, name);
  return rig;
}

Rig load_rig(const std::string& path) {
  const std::string text = read_file(path, kRigReadLimit);
  return rig_from_json(parse_json(text, path), path);
}

nlohmann::json rig_to_json(const Rig& rig) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["name"] = rig.name;
  if (!rig.description.empty()) j["description"] = rig.description;
  j["side"] = side_name(rig.side);
  j["coordinates"] = {{"handedness", rig.handedness}, {"metres_per_unit", rig.metres_per_unit},
                      {"bone_axis", rig.bone_axis}};
  j["palm_axes"] = {{"back", vec_json(rig.back)}, {"fingers", vec_json(rig.fingers)}, {"thumb", vec_json(rig.thumb)}};
  nlohmann::json ref = nlohmann::json::object();
  for (int k = 0; k < kDrivingJoints; ++k) {
    const Eigen::Vector3d& e = rig.reference[static_cast<std::size_t>(k)];
    if (e != Eigen::Vector3d::Zero()) ref[driving_joint_name(k)] = vec_json(e);
  }
  if (!ref.empty()) j["reference_pose"] = ref;
  nlohmann::json joints = nlohmann::json::array();
  for (const RigJoint& jt : rig.joints) {
    nlohmann::json o;
    o["name"] = jt.name;
    o["parent"] = jt.parent < 0 ? nlohmann::json(nullptr)
                                : nlohmann::json(rig.joints[static_cast<std::size_t>(jt.parent)].name);
    o["rotation"] = quat_json(jt.rotation);
    o["translation"] = vec_json(jt.translation);
    const char* d = drive_name(jt);
    o["drive"] = d ? std::string(d) : driving_joint_name(jt.source);
    joints.push_back(std::move(o));
  }
  j["joints"] = std::move(joints);
  return j;
}

std::string rig_file_text(const Rig& rig) {
  const nlohmann::json j = rig_to_json(rig);
  std::string out = "{\n";
  for (const char* key : {"format", "version", "name", "description", "side", "coordinates", "palm_axes",
                          "reference_pose"}) {
    if (j.contains(key)) out += "  \"" + std::string(key) + "\": " + j[key].dump() + ",\n";
  }
  out += "  \"joints\": [\n";
  const nlohmann::json& joints = j["joints"];
  for (std::size_t i = 0; i < joints.size(); ++i) {
    out += "    " + joints[i].dump() + (i + 1 < joints.size() ? ",\n" : "\n");
  }
  out += "  ]\n}\n";
  return out;
}

RigApplier::RigApplier(const Rig& rig, const HandLayout& layout)
    : rig_(rig), layout_(layout), source_(skeleton_angle_sources(layout)) {}

void RigApplier::apply(const double* angles_deg, RigPose& pose) const {
  if (pose.position.size() != rig_.joints.size() || pose.rotation.size() != rig_.joints.size() ||
      pose.local.size() != rig_.joints.size()) {
    throw_shape_error("RigApplier::apply", "pose", Shape{1, static_cast<Index>(pose.rotation.size())}, "rig",
                      Shape{1, static_cast<Index>(rig_.joints.size())}, "make the pose with make_pose(rig)");
  }
  std::array<Quat, kDrivingJoints> q;
  for (int f = 0; f < kSkeletonFingers; ++f) {
    const int s = source_[static_cast<std::size_t>(f)];
    for (int k = 0; k < kJointsPerFinger; ++k) {
      const Quat ours = s >= 0 ? unity_euler_to_quat(Eigen::Vector3d{angles_deg[s + kAnglesPerJoint * k],
                                                                     angles_deg[s + kAnglesPerJoint * k + 1],
                                                                     angles_deg[s + kAnglesPerJoint * k + 2]})
                               : Quat{};
      q[static_cast<std::size_t>(f * kJointsPerFinger + k)] = to_rig(rig_, ours);
    }
  }
  for (int i : rig_.order) {
    const auto u = static_cast<std::size_t>(i);
    const RigJoint& j = rig_.joints[u];
    if (j.parent < 0) {
      pose.position[u].setZero();
      pose.rotation[u] = Quat{};
      pose.local[u] = quat_canonical(quat_normalized(j.rotation));
      continue;
    }
    const auto p = static_cast<std::size_t>(j.parent);
    pose.position[u] = pose.position[p] + quat_rotate(pose.rotation[p], j.translation);
    Quat g;
    switch (j.drive) {
      case RigDrive::kJoint: g = quat_mul(q[static_cast<std::size_t>(j.source)], rig_.rest_offset[u]); break;
      case RigDrive::kPalm: g = rig_.rest_offset[u]; break;
      case RigDrive::kParent: g = quat_mul(pose.rotation[p], rig_.rest_offset[u]); break;
    }
    pose.rotation[u] = quat_canonical(quat_normalized(g));
    pose.local[u] = quat_canonical(quat_normalized(quat_mul(pose.rotation[p].conjugate(), pose.rotation[u])));
  }
}

}  // namespace handretarget
