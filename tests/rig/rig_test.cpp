#include <catch2/catch.hpp>

#include <filesystem>
#include <functional>
#include <string>

#include <Eigen/Dense>

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/rotation.h"
#include "handretarget/data/skeleton.h"
#include "handretarget/rig/gltf_rig.h"
#include "handretarget/rig/rig.h"

using namespace handretarget;

namespace {

const HandSide kSides[] = {HandSide::kLeft, HandSide::kRight};

std::vector<Rig> shipped_rigs() {
  std::vector<Rig> out;
  for (const std::string& kind : shipped_rig_kinds()) {
    for (HandSide s : kSides) out.push_back(resolve_rig(kind, s, true, "--rig"));
  }
  return out;
}

int joint_index(const Rig& rig, const std::string& name) {
  for (int i = 0; i < rig.n_joints(); ++i) {
    if (rig.joints[static_cast<std::size_t>(i)].name == name) return i;
  }
  FAIL("no joint " << name << " in " << rig.name);
  return -1;
}

Eigen::Matrix3d mat(const Quat& q) { return quat_to_matrix(q); }

// A row of random angles (15 joints, five fingers), every triple in the canonical range.
Eigen::VectorXd random_row(std::uint32_t& state) {
  Eigen::VectorXd a(45);
  for (int i = 0; i < 45; ++i) {
    state = state * 1664525u + 1013904223u;
    a(i) = (static_cast<double>(state >> 8) / 16777216.0 - 0.5) * (i % 3 == 0 ? 170.0 : 340.0);
  }
  return a;
}

// A fist: each finger bone flexed about the palm's +Z towards -X (palmar), the thumb less.
Eigen::VectorXd fist_row() {
  Eigen::VectorXd a = Eigen::VectorXd::Zero(45);
  const double finger[3] = {80.0, 170.0, -130.0}, thumb[3] = {40.0, 80.0, 120.0};
  for (int f = 0; f < 5; ++f) {
    for (int k = 0; k < 3; ++k) a(9 * f + 3 * k + 2) = f == 0 ? thumb[k] : finger[k];
  }
  return a;
}

std::string glb_path(HandSide side) {
  return std::string(HANDRETARGET_SOURCE_DIR) + "/tests/rigs/node_modules/@webxr-input-profiles/assets/dist/profiles/"
         "generic-hand/" + side_name(side) + ".glb";
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST_CASE("shipped rigs: every kind for both hands, the reference pose gives the bind pose", "[rig]") {
  const std::vector<Rig> rigs = shipped_rigs();
  REQUIRE(rigs.size() >= 6);
  for (const Rig& rig : rigs) {
    INFO(rig.name);
    const RigApplier a(rig, HandLayout::five_fingers());
    RigPose pose = make_pose(rig);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(45);
    a.apply(zero.data(), pose);
    for (int i = 0; i < rig.n_joints(); ++i) {
      const auto u = static_cast<std::size_t>(i);
      INFO(rig.joints[u].name);
      CHECK((pose.position[u] - rig.bind_position[u]).norm() < 1e-5);
      CHECK(geodesic_angle_deg(pose.rotation[u], rig.bind_rotation[u]) < 1e-5);
      CHECK(geodesic_angle_deg(pose.local[u], rig.joints[u].rotation) < 1e-5);
    }
  }
  CHECK(rigs[0].n_joints() == 26);  // openxr
  CHECK(rigs[0].joints[0].name == "XR_HAND_JOINT_PALM_EXT");
  CHECK(rigs[0].joints[25].name == "XR_HAND_JOINT_LITTLE_TIP_EXT");
}

TEST_CASE("rig poses: unit quaternions with w >= 0, children at their parent's pose applied to the bind offset",
          "[rig]") {
  std::uint32_t state = 7;
  for (const Rig& rig : shipped_rigs()) {
    INFO(rig.name);
    const RigApplier a(rig, HandLayout::five_fingers());
    RigPose pose = make_pose(rig);
    for (int row = 0; row < 20; ++row) {
      const Eigen::VectorXd angles = random_row(state);
      a.apply(angles.data(), pose);
      for (int i = 0; i < rig.n_joints(); ++i) {
        const auto u = static_cast<std::size_t>(i);
        CHECK(std::abs(pose.rotation[u].norm() - 1.0) < 1e-12);
        CHECK(std::abs(pose.local[u].norm() - 1.0) < 1e-12);
        CHECK(pose.rotation[u].w >= 0.0);
        const int p = rig.joints[u].parent;
        if (p < 0) continue;
        const auto up = static_cast<std::size_t>(p);
        const Eigen::Vector3d expect = pose.position[up] + mat(pose.rotation[up]) * rig.joints[u].translation;
        CHECK((pose.position[u] - expect).norm() < 1e-12);
        CHECK(geodesic_angle_deg(mat(pose.rotation[up]) * mat(pose.local[u]), mat(pose.rotation[u])) < 1e-9);
      }
    }
  }
}

TEST_CASE("openxr: the bone from each joint to the next lies along the joint's -Z", "[rig]") {
  std::uint32_t state = 11;
  for (HandSide side : kSides) {
    const Rig rig = resolve_rig("openxr", side, true, "--rig");
    const RigApplier a(rig, HandLayout::five_fingers());
    RigPose pose = make_pose(rig);
    for (int row = 0; row < 50; ++row) {
      const Eigen::VectorXd angles = row == 0 ? fist_row() : random_row(state);
      a.apply(angles.data(), pose);
      int checked = 0;
      for (int c = 0; c < rig.n_joints(); ++c) {
        const int p = rig.joints[static_cast<std::size_t>(c)].parent;
        if (p < 0 || p == rig.root) continue;  // the wrist's children start their own bones
        const auto up = static_cast<std::size_t>(p);
        const Eigen::Vector3d bone = pose.position[static_cast<std::size_t>(c)] - pose.position[up];
        const Eigen::Vector3d minus_z = mat(pose.rotation[up]) * Eigen::Vector3d(0, 0, -1);
        const double deg = rad_to_deg(std::atan2(bone.cross(minus_z).norm(), bone.dot(minus_z)));
        INFO(rig.name << " " << rig.joints[up].name);
        CHECK(deg < 0.5);
        ++checked;
      }
      CHECK(checked == 19);  // 4 thumb bones less the wrist's: 3; 4 per finger: 16
    }
  }
}

TEST_CASE("openxr: a driven joint's rotation maps back to ours through the palm axes", "[rig]") {
  // M: our palm frame (+X back, +Y fingers, +Z thumb) onto OpenXR's left hand (+Y, -Z, +X).
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(0, 1, 0);
  m.col(1) = Eigen::Vector3d(0, 0, -1);
  m.col(2) = Eigen::Vector3d(1, 0, 0);
  const Rig rig = resolve_rig("openxr", HandSide::kLeft, true, "--rig");
  const RigApplier a(rig, HandLayout::five_fingers());
  RigPose pose = make_pose(rig);
  std::uint32_t state = 3;
  const Eigen::VectorXd angles = random_row(state);
  a.apply(angles.data(), pose);
  const int ip = joint_index(rig, "XR_HAND_JOINT_INDEX_PROXIMAL_EXT");
  const Eigen::Matrix3d ours = unity_euler_to_matrix(Eigen::Vector3d(angles(9), angles(10), angles(11)));
  CHECK(geodesic_angle_deg(Eigen::Matrix3d(m.transpose() * mat(pose.rotation[static_cast<std::size_t>(ip)]) * m),
                           ours) < 1e-9);
}

TEST_CASE("real recording: the rotation between consecutive joints of a finger is ours on every row", "[rig][real]") {
  const std::filesystem::path path = std::filesystem::path(HANDRETARGET_SHARED_DATA_DIR) / "hand_dataset_4.csv";
  if (!std::filesystem::exists(path)) {
    WARN("SKIPPED: real glove recordings not found at " + path.string());
    return;
  }
  const Recording rec = load_recording(path.string());
  for (const std::string& kind : {std::string("openxr"), std::string("xr-hands"), std::string("vrm1")}) {
    for (HandSide side : kSides) {
      const Rig rig = resolve_rig(kind, side, true, "--rig");
      const RigApplier a(rig, rec.layout);
      RigPose pose = make_pose(rig);
      const std::vector<int> fingers = skeleton_fingers(rec.layout);
      // Each driven joint of the rig by our joint index.
      std::array<int, kDrivingJoints> joint_of{};
      joint_of.fill(-1);
      for (int i = 0; i < rig.n_joints(); ++i) {
        const RigJoint& j = rig.joints[static_cast<std::size_t>(i)];
        if (j.drive == RigDrive::kJoint) joint_of[static_cast<std::size_t>(j.source)] = i;
      }
      double worst = 0.0;
      Eigen::VectorXd row(rec.angles.cols());
      for (Index r = 0; r < rec.angles.rows(); ++r) {
        row = rec.angles.row(r).transpose();
        a.apply(row.data(), pose);
        for (std::size_t fi = 0; fi < fingers.size(); ++fi) {
          for (int k = 1; k < kJointsPerFinger; ++k) {
            const int f = fingers[fi];
            const auto rp = static_cast<std::size_t>(joint_of[static_cast<std::size_t>(f * 3 + k - 1)]);
            const auto rc = static_cast<std::size_t>(joint_of[static_cast<std::size_t>(f * 3 + k)]);
            const Eigen::Matrix3d rig_rel = mat(pose.rotation[rp]).transpose() * mat(pose.rotation[rc]);
            const Eigen::Matrix3d ours_p = unity_euler_to_matrix(joint_triple(rec.angles, r, static_cast<int>(fi * 3) + k - 1));
            const Eigen::Matrix3d ours_c = unity_euler_to_matrix(joint_triple(rec.angles, r, static_cast<int>(fi * 3) + k));
            const double ours_deg = geodesic_angle_deg(ours_p, ours_c);
            const double rig_deg = geodesic_angle_deg(Eigen::Matrix3d::Identity(), rig_rel);
            worst = std::max(worst, std::abs(ours_deg - rig_deg));
          }
        }
      }
      INFO(rig.name << " over " << rec.angles.rows() << " rows");
      CHECK(worst < 1e-3);
    }
  }
}

TEST_CASE("left and right rigs of one kind give mirror-image positions, mirroring twice is the identity", "[rig]") {
  std::uint32_t state = 5;
  for (const std::string& kind : standard_rig_kinds()) {
    const Rig l = standard_rig(kind, HandSide::kLeft, HandSkeleton::adult());
    const Rig r = standard_rig(kind, HandSide::kRight, HandSkeleton::adult());
    // The map from the left hand's axes to the right's: an improper rotation (a mirror).
    Eigen::Matrix3d al, ar;
    al << l.back, l.fingers, l.thumb;
    ar << r.back, r.fingers, r.thumb;
    const Eigen::Matrix3d p = ar * al.transpose();
    CHECK(p.determinant() == Approx(-1.0));
    const RigApplier la(l, HandLayout::five_fingers()), ra(r, HandLayout::five_fingers());
    RigPose lp = make_pose(l), rp = make_pose(r);
    for (int row = 0; row < 20; ++row) {
      const Eigen::VectorXd angles = random_row(state);
      la.apply(angles.data(), lp);
      ra.apply(angles.data(), rp);
      for (int i = 0; i < l.n_joints(); ++i) {
        const auto u = static_cast<std::size_t>(i);
        CHECK((rp.position[u] - p * lp.position[u]).norm() < 1e-12);
      }
    }
  }
  for (int row = 0; row < 20; ++row) {
    const Eigen::VectorXd angles = random_row(state);
    std::vector<float> f(angles.data(), angles.data() + angles.size());
    std::vector<float> g = f;
    mirror_angles_deg(g.data(), 45);
    mirror_angles_deg(g.data(), 45);
    for (std::size_t i = 0; i < f.size(); ++i) CHECK(g[i] == (f[i] == -180.0f ? 180.0f : f[i]));
    const Quat q = unity_euler_to_quat(Eigen::Vector3d(angles(0), angles(1), angles(2)));
    const Quat qq = mirror_quat(mirror_quat(q));
    CHECK((qq.w == q.w && qq.x == q.x && qq.y == q.y && qq.z == q.z));
  }
}

TEST_CASE("a rig of our own skeleton gives back forward kinematics' positions (round trip through its file)",
          "[rig]") {
  const HandSkeleton s = HandSkeleton::adult();
  const Rig made = standard_rig("skeleton", HandSide::kLeft, s);
  const Rig rig = rig_from_json(parse_json(rig_file_text(made), "skeleton-left.json"), "skeleton-left.json");
  std::uint32_t state = 13;
  for (const char* letters : {"TIMRP", "TIM"}) {
    const HandLayout layout = HandLayout::from_letters(letters);
    const RigApplier a(rig, layout);
    RigPose pose = make_pose(rig);
    for (int row = 0; row < 50; ++row) {
      const Eigen::VectorXd full = row == 0 ? fist_row() : random_row(state);
      const Eigen::VectorXd angles = full.head(layout.n_angles());
      a.apply(angles.data(), pose);
      const HandPose fk = forward_kinematics(s, layout, angles);
      const char* const titles[] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};
      for (int f = 0; f < kSkeletonFingers; ++f) {
        const std::string t = titles[f];
        for (int k = 0; k < 3; ++k) {
          const std::string name = k < 2 ? t + "0" + static_cast<char>('2' + k) : t + "Tip";
          const Eigen::Vector3d p = pose.position[static_cast<std::size_t>(joint_index(rig, name))];
          INFO(letters << " " << name);
          CHECK((p - fk.joint[static_cast<std::size_t>(f)][static_cast<std::size_t>(k)]).norm() < 1e-3);
        }
      }
    }
  }
}

TEST_CASE("a fist puts every fingertip of every shipped rig nearer the wrist than the open hand", "[rig]") {
  for (const Rig& rig : shipped_rigs()) {
    const RigApplier a(rig, HandLayout::five_fingers());
    RigPose open = make_pose(rig), fist = make_pose(rig);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(45), closed = fist_row();
    a.apply(zero.data(), open);
    a.apply(closed.data(), fist);
    // The last joint of each finger chain: a tip, or the distal bone (VRM has no tips); its far
    // end is where the distal bone's rotation sends the bone, so compare the distal joints' children
    // where there are any, else the distal joints themselves plus their bone.
    int tips = 0;
    for (int i = 0; i < rig.n_joints(); ++i) {
      bool has_child = false;
      for (const RigJoint& j : rig.joints) has_child = has_child || j.parent == i;
      if (has_child || i == rig.root || rig.joints[static_cast<std::size_t>(i)].drive == RigDrive::kPalm) continue;
      const auto u = static_cast<std::size_t>(i);
      // A childless distal joint: its tip is one distal length along its own bone.
      Eigen::Vector3d o = open.position[u], c = fist.position[u];
      if (rig.joints[u].drive == RigDrive::kJoint) {
        const auto up = static_cast<std::size_t>(rig.joints[u].parent);
        const Eigen::Vector3d bone_local =
            mat(rig.bind_rotation[u]).transpose() * (rig.bind_position[u] - rig.bind_position[up]);
        o += mat(open.rotation[u]) * bone_local;
        c += mat(fist.rotation[u]) * bone_local;
      }
      INFO(rig.name << " " << rig.joints[u].name);
      CHECK(c.norm() < o.norm());
      ++tips;
    }
    INFO(rig.name);
    CHECK(tips == 5);
  }
}

TEST_CASE("rig files: a bad one fails in one line naming the file and the joint", "[rig]") {
  const Rig base = standard_rig("openxr", HandSide::kLeft, HandSkeleton::adult());
  const nlohmann::json good = rig_to_json(base);
  REQUIRE_NOTHROW(rig_from_json(good, "ok.json"));
  const auto edit = [&](const std::function<void(nlohmann::json&)>& f) {
    nlohmann::json j = good;
    f(j);
    return message_of([&] { rig_from_json(j, "bad.json"); });
  };
  // joints[7] is INDEX_PROXIMAL, [8] INDEX_INTERMEDIATE.
  const std::string cycle = edit([](nlohmann::json& j) {
    j["joints"][7]["parent"] = "XR_HAND_JOINT_INDEX_INTERMEDIATE_EXT";
  });
  CHECK_THAT(cycle, Catch::Contains("bad.json: joint 'XR_HAND_JOINT_INDEX_") && Catch::Contains("cycle"));
  const std::string missing = edit([](nlohmann::json& j) { j["joints"][8]["parent"] = "XR_HAND_JOINT_INDEX_PROX"; });
  CHECK(missing == "bad.json: joint 'XR_HAND_JOINT_INDEX_INTERMEDIATE_EXT' (joints[8]): parent "
                   "'XR_HAND_JOINT_INDEX_PROX' is not a joint of the rig");
  const std::string nonunit = edit([](nlohmann::json& j) { j["joints"][8]["rotation"] = {0, 0, 0, 1.01}; });
  CHECK_THAT(nonunit, Catch::StartsWith("bad.json: joint 'XR_HAND_JOINT_INDEX_INTERMEDIATE_EXT' (joints[8]): rotation: "
                                        "not a unit quaternion (norm 1.01"));
  const std::string nan = message_of([&] {
    std::string text = rig_file_text(base);
    const std::string unit = "[0.0,0.0,0.0,1.0]";
    const auto at = text.find(unit);
    REQUIRE(at != std::string::npos);
    text.replace(at, unit.size(), "[0.0,0.0,0.0,1e999]");
    rig_from_json(parse_json(text, "nan.json"), "nan.json");
  });
  CHECK_THAT(nan, Catch::StartsWith("nan.json: "));
  const std::string undrivable = edit([](nlohmann::json& j) { j["joints"][8]["drive"] = "Index04"; });
  CHECK_THAT(undrivable, Catch::StartsWith("bad.json: joint 'XR_HAND_JOINT_INDEX_INTERMEDIATE_EXT' (joints[8]): "
                                           "drive: \"Index04\" is none of our joints"));
  const std::string twice = edit([](nlohmann::json& j) { j["joints"][9]["name"] = "XR_HAND_JOINT_INDEX_PROXIMAL_EXT"; });
  CHECK_THAT(twice, Catch::StartsWith("bad.json: joint 'XR_HAND_JOINT_INDEX_PROXIMAL_EXT' (joints[9]): the name is also "
                                      "joints[7]'s"));
  const std::string second_root = edit([](nlohmann::json& j) { j["joints"][8]["parent"] = nullptr; });
  CHECK_THAT(second_root, Catch::Contains("joints[8]): a second root"));
  const std::string axes = edit([](nlohmann::json& j) { j["palm_axes"]["thumb"] = {-1, 0, 0}; });
  CHECK_THAT(axes, Catch::StartsWith("bad.json: palm_axes describe a right hand in right-handed coordinates"));
  const std::string unknown = edit([](nlohmann::json& j) { j["joints"][3]["rotaton"] = {0, 0, 0, 1}; });
  CHECK_THAT(unknown, Catch::StartsWith("bad.json: joint 'XR_HAND_JOINT_THUMB_PROXIMAL_EXT' (joints[3])") &&
                         Catch::Contains("rotaton"));
  for (const std::string* m : {&cycle, &missing, &nonunit, &nan, &undrivable, &twice, &second_root, &axes, &unknown}) {
    CHECK(m->find('\n') == std::string::npos);
  }
}

TEST_CASE("glTF: a file without a skin, a bad GLB container and unplaced bones are refused", "[rig]") {
  const nlohmann::json no_skin = nlohmann::json::parse(R"({"asset": {"version": "2.0"}, "nodes": [{"name": "wrist"}]})");
  CHECK(message_of([&] { rig_from_gltf(no_skin, HandSide::kLeft, "hand.glb"); }) ==
        "hand.glb: no skin (skins is missing or empty): rig --from reads a skinned hand");
  const nlohmann::json few = nlohmann::json::parse(
      R"({"asset": {"version": "2.0"}, "nodes": [{"name": "wrist"}, {"name": "thumb-metacarpal"}],
          "skins": [{"joints": [0, 1]}]})");
  CHECK_THAT(message_of([&] { rig_from_gltf(few, HandSide::kLeft, "few.glb"); }),
             Catch::StartsWith("few.glb: could not place 14 bone(s) of the left hand: thumb proximal, thumb distal, "
                               "index proximal") &&
                 Catch::Contains("closest: WebXR hand joint names"));
  CHECK(message_of([] { parse_gltf(std::string("glTF\x01\0\0\0", 8), "x.glb"); }) ==
        "x.glb: byte 8: a GLB starts with a 12-byte header; the file has 8 bytes");
  std::string glb("glTF\x02\0\0\0\x14\0\0\0\x10\0\0\0JSON", 20);
  CHECK(message_of([&] { parse_gltf(glb, "y.glb"); }) == "y.glb: byte 12: chunk length 16 runs past the end of the file");
  glb[8] = 0x15;
  CHECK_THAT(message_of([&] { parse_gltf(glb, "z.glb"); }), Catch::StartsWith("z.glb: byte 8: the header's length 21"));
}

TEST_CASE("webxr-generic-hand: the shipped rig is what rig --from reads from the package's GLB", "[rig]") {
  for (HandSide side : kSides) {
    const std::string path = glb_path(side);
    if (!std::filesystem::exists(path)) {
      WARN("SKIPPED: " + path + " not installed (scripts/install-deps.sh runs npm ci in tests/rigs)");
      return;
    }
    const Rig read = load_gltf_rig(path, side);
    const Rig shipped = resolve_rig("webxr-generic-hand", side, true, "--rig");
    REQUIRE(read.n_joints() == 25);
    REQUIRE(shipped.n_joints() == 25);
    for (std::size_t i = 0; i < 25; ++i) {
      INFO(shipped.joints[i].name);
      CHECK(read.joints[i].name == shipped.joints[i].name);
      CHECK(read.joints[i].parent == shipped.joints[i].parent);
      CHECK((read.joints[i].translation - shipped.joints[i].translation).norm() < 1e-5);
      CHECK(geodesic_angle_deg(read.joints[i].rotation, shipped.joints[i].rotation) < 1e-5);
    }
    CHECK((read.back - shipped.back).norm() < 1e-5);
  }
}

namespace {

// A skinned glTF of the vrm1 rig's bones (a hand under a rotated, scaled armature), its nodes
// named by `name(finger, bone)` (finger -1: the hand), with an optional VRM humanoid extension.
nlohmann::json vrm1_as_gltf(const Rig& rig, const std::function<std::string(int, int)>& name, const std::string& ext) {
  nlohmann::json nodes = nlohmann::json::array();
  // Node 0: the armature, turned 90 degrees about X, scaled 0.5 and moved.
  nodes.push_back({{"name", "Armature"}, {"rotation", {0.7071067811865476, 0.0, 0.0, 0.7071067811865476}},
                   {"scale", {0.5, 0.5, 0.5}}, {"translation", {1.0, 2.0, 3.0}}, {"children", {1}}});
  nlohmann::json bones_v1 = nlohmann::json::object(), bones_v0 = nlohmann::json::array();
  const char* const fingers_v1[] = {"Thumb", "Index", "Middle", "Ring", "Little"};
  const std::string s = side_name(rig.side);
  for (int i = 0; i < rig.n_joints(); ++i) {
    const RigJoint& j = rig.joints[static_cast<std::size_t>(i)];
    const int f = j.source < 0 ? -1 : j.source / 3, k = j.source < 0 ? -1 : j.source % 3;
    nlohmann::json node = {{"name", name(f, k)},
                           {"translation", {2.0 * j.translation.x(), 2.0 * j.translation.y(), 2.0 * j.translation.z()}},
                           {"rotation", {j.rotation.x, j.rotation.y, j.rotation.z, j.rotation.w}}};
    nlohmann::json children = nlohmann::json::array();
    for (int c = 0; c < rig.n_joints(); ++c) {
      if (rig.joints[static_cast<std::size_t>(c)].parent == i) children.push_back(c + 1);
    }
    if (!children.empty()) node["children"] = children;
    nodes.push_back(node);
    const char* const parts_v1[] = {"Metacarpal", "Proximal", "Distal"};
    const char* const parts_finger[] = {"Proximal", "Intermediate", "Distal"};
    const char* const parts_v0_thumb[] = {"Proximal", "Intermediate", "Distal"};
    const std::string v1 = f < 0 ? s + "Hand" : s + fingers_v1[f] + (f == 0 ? parts_v1[k] : parts_finger[k]);
    const std::string v0 = f < 0 ? s + "Hand" : s + fingers_v1[f] + (f == 0 ? parts_v0_thumb[k] : parts_finger[k]);
    bones_v1[v1] = {{"node", i + 1}};
    bones_v0.push_back({{"bone", v0}, {"node", i + 1}});
  }
  nlohmann::json skin_joints = nlohmann::json::array();
  for (int i = 0; i < rig.n_joints(); ++i) skin_joints.push_back(i + 1);
  nlohmann::json g = {{"asset", {{"version", "2.0"}}}, {"nodes", nodes}, {"skins", {{{"joints", skin_joints}}}}};
  if (ext == "VRMC_vrm") g["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"] = bones_v1;
  if (ext == "VRM") g["extensions"]["VRM"]["humanoid"]["humanBones"] = bones_v0;
  return g;
}

}  // namespace

TEST_CASE("rig --from places the bones of VRM 1.0 and 0.x humanoids and of Mixamo, Rigify and Unity-style names",
          "[rig]") {
  for (HandSide side : kSides) {
    const Rig vrm = standard_rig("vrm1", side, HandSkeleton::adult());
    const bool left = side == HandSide::kLeft;
    const std::string L = left ? "Left" : "Right", l = left ? "L" : "R";
    const char* const mixamo[] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};
    const char* const rigify[] = {"thumb", "f_index", "f_middle", "f_ring", "f_pinky"};
    const char* const unity[] = {"Thumb", "Index", "Middle", "Ring", "Little"};
    const char* const unity_parts[] = {"Proximal", "Intermediate", "Distal"};
    struct Case {
      const char* what;
      std::function<std::string(int, int)> name;
      std::string ext;
      const char* method;
    };
    const std::vector<Case> cases = {
        {"VRM 1.0", [](int f, int k) { return "J_Bip_" + std::to_string(f) + "_" + std::to_string(k); }, "VRMC_vrm",
         "VRM 1.0"},
        {"VRM 0.x", [](int f, int k) { return "bone" + std::to_string(f) + std::to_string(k); }, "VRM", "VRM 0.x"},
        {"Mixamo",
         [&](int f, int k) {
           return f < 0 ? "mixamorig:" + L + "Hand" : "mixamorig:" + L + "Hand" + mixamo[f] + std::to_string(k + 1);
         },
         "", "Mixamo"},
        {"Rigify",
         [&](int f, int k) {
           return f < 0 ? "DEF-hand." + l : "DEF-" + std::string(rigify[f]) + ".0" + std::to_string(k + 1) + "." + l;
         },
         "", "Rigify"},
        {"Unity-style",
         [&](int f, int k) { return f < 0 ? L + "Hand" : L + " " + unity[f] + " " + unity_parts[k]; }, "",
         "Unity-style"},
    };
    for (const Case& c : cases) {
      INFO(c.what << " " << side_name(side));
      const Rig got = rig_from_gltf(vrm1_as_gltf(vrm, c.name, c.ext), side, "avatar.glb");
      CHECK_THAT(got.description, Catch::Contains(c.method));
      REQUIRE(got.n_joints() == vrm.n_joints());
      for (std::size_t i = 1; i < got.joints.size(); ++i) {
        INFO(got.joints[i].name);
        CHECK(got.joints[i].source == vrm.joints[i].source);
        CHECK(got.joints[i].parent == vrm.joints[i].parent);
        // World scale 0.5 undoes the doubled translations; the armature's turn is taken out.
        CHECK((got.joints[i].translation - vrm.joints[i].translation).norm() < 1e-12);
        CHECK(geodesic_angle_deg(got.joints[i].rotation, vrm.joints[i].rotation) < 1e-9);
      }
      // Measured palm axes: within the 4 degrees the middle knuckle sits off the fingers' line.
      CHECK(rad_to_deg(std::acos(std::min(1.0, got.fingers.dot(vrm.fingers)))) < 5.0);
      CHECK(rad_to_deg(std::acos(std::min(1.0, got.back.dot(vrm.back)))) < 5.0);
      CHECK(got.bone_axis == vrm.bone_axis);
    }
  }
}
