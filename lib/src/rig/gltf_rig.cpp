#include "handretarget/rig/gltf_rig.h"

#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <regex>

#include <Eigen/Dense>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"

namespace handretarget {
namespace {

constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942;   // "BIN\0"

std::uint32_t u32(std::string_view b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<std::size_t>(i)]);
  return v;
}

[[noreturn]] void bad_glb(const std::string& name, std::size_t at, const std::string& what) {
  throw ParseError(name + ": byte " + std::to_string(at) + ": " + what);
}

// A bone slot: the wrist, or finger f (TIMRP) part p: 0 metacarpal (fingers only), 1..3 the bones
// our joints (f, p - 1) drive (the thumb's: metacarpal, proximal, distal), 4 the tip.
constexpr int kWristSlot = 0;
constexpr int kParts = 5;
constexpr int kSlots = 1 + kSkeletonFingers * kParts;
int slot(int f, int p) { return 1 + f * kParts + p; }
bool required(int s) {
  if (s == kWristSlot) return true;
  const int p = (s - 1) % kParts;
  return p >= 1 && p <= 3;
}
bool usable(int s) { return s == kWristSlot || !((s - 1) / kParts == 0 && (s - 1) % kParts == 0); }
std::string slot_name(int s) {
  if (s == kWristSlot) return "hand (wrist)";
  static const char* const fingers[] = {"thumb", "index", "middle", "ring", "pinky"};
  static const char* const thumb[] = {"-", "metacarpal", "proximal", "distal", "tip"};
  static const char* const finger[] = {"metacarpal", "proximal", "intermediate", "distal", "tip"};
  const int f = (s - 1) / kParts, p = (s - 1) % kParts;
  return std::string(fingers[f]) + " " + (f == 0 ? thumb[p] : finger[p]);
}

int finger_index(const std::string& w) {
  static const char* const names[] = {"thumb", "index", "middle", "ring", "pinky"};
  for (int f = 0; f < kSkeletonFingers; ++f) {
    if (w == names[f]) return f;
  }
  return w == "little" ? 4 : -1;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A naming scheme: a node name (and the side asked for) to a slot, or -1.
struct Pattern {
  const char* label;
  int (*match)(const std::string& name, HandSide side);
};

int match_webxr(const std::string& name, HandSide) {
  static const std::regex thumb("thumb-(metacarpal|phalanx-proximal|phalanx-distal|tip)");
  static const std::regex finger("(index|middle|ring|pinky)-finger-(metacarpal|phalanx-proximal|phalanx-intermediate|"
                                 "phalanx-distal|tip)");
  std::smatch m;
  if (name == "wrist") return kWristSlot;
  if (std::regex_match(name, m, thumb)) {
    const std::string p = m[1];
    return slot(0, p == "metacarpal" ? 1 : p == "phalanx-proximal" ? 2 : p == "phalanx-distal" ? 3 : 4);
  }
  if (std::regex_match(name, m, finger)) {
    const std::string p = m[2];
    const int part = p == "metacarpal" ? 0 : p == "phalanx-proximal" ? 1 : p == "phalanx-intermediate" ? 2
                     : p == "phalanx-distal"                          ? 3 : 4;
    return slot(finger_index(m[1]), part);
  }
  return -1;
}

int match_mixamo(const std::string& raw, HandSide side) {
  static const std::regex bone("(left|right)hand(thumb|index|middle|ring|pinky)([1-4])");
  std::string name = lower(raw);
  if (const auto colon = name.rfind(':'); colon != std::string::npos) name = name.substr(colon + 1);
  const std::string s = side_name(side);
  if (name == s + "hand") return kWristSlot;
  std::smatch m;
  if (!std::regex_match(name, m, bone) || m[1] != s) return -1;
  return slot(finger_index(m[2]), m[3].str()[0] - '0');
}

int match_rigify(const std::string& raw, HandSide side) {
  static const std::regex bone("(?:def-)?(thumb|f_index|f_middle|f_ring|f_pinky)\\.0([1-3])\\.([lr])");
  static const std::regex palm("(?:def-)?palm\\.0([1-4])\\.([lr])");
  static const std::regex hand("(?:def-)?hand\\.([lr])");
  const std::string name = lower(raw), s = side == HandSide::kLeft ? "l" : "r";
  std::smatch m;
  if (std::regex_match(name, m, hand)) return m[1] == s ? kWristSlot : -1;
  if (std::regex_match(name, m, palm)) return m[2] == s ? slot(m[1].str()[0] - '0', 0) : -1;
  if (!std::regex_match(name, m, bone) || m[3] != s) return -1;
  std::string f = m[1];
  if (f.rfind("f_", 0) == 0) f = f.substr(2);
  return slot(finger_index(f), m[2].str()[0] - '0');
}

// Unity's HumanBodyBones and VRM 1.0 spell the bones alike ("Left Index Intermediate",
// "leftIndexIntermediate") but number the thumb differently: HumanBodyBones' thumb is Proximal,
// Intermediate, Distal; VRM 1.0's is Metacarpal, Proximal, Distal. Both are our thumb's three bones.
std::optional<std::pair<int, std::string>> unity_like(const std::string& raw, HandSide side) {
  std::string name;
  for (char c : lower(raw)) {
    if (std::isalnum(static_cast<unsigned char>(c))) name += c;
  }
  const std::string s = side_name(side);
  if (name.rfind(s, 0) != 0) return std::nullopt;
  name = name.substr(s.size());
  if (name == "hand") return std::make_pair(-1, std::string("hand"));
  static const std::regex bone("(thumb|index|middle|ring|little|pinky)(metacarpal|proximal|intermediate|distal)");
  std::smatch m;
  if (!std::regex_match(name, m, bone)) return std::nullopt;
  return std::make_pair(finger_index(m[1]), m[2].str());
}

int match_vrm1_names(const std::string& raw, HandSide side) {
  const auto u = unity_like(raw, side);
  if (!u) return -1;
  if (u->first < 0) return kWristSlot;
  const std::string& p = u->second;
  if (u->first == 0) {
    if (p == "intermediate") return -1;
    return slot(0, p == "metacarpal" ? 1 : p == "proximal" ? 2 : 3);
  }
  return slot(u->first, p == "metacarpal" ? 0 : p == "proximal" ? 1 : p == "intermediate" ? 2 : 3);
}

int match_unity(const std::string& raw, HandSide side) {
  const auto u = unity_like(raw, side);
  if (!u) return -1;
  if (u->first < 0) return kWristSlot;
  const std::string& p = u->second;
  if (u->first == 0) {
    if (p == "metacarpal") return -1;
    return slot(0, p == "proximal" ? 1 : p == "intermediate" ? 2 : 3);
  }
  return slot(u->first, p == "metacarpal" ? 0 : p == "proximal" ? 1 : p == "intermediate" ? 2 : 3);
}

const Pattern kPatterns[] = {{"WebXR hand joint names", match_webxr},
                             {"Mixamo names", match_mixamo},
                             {"Rigify names", match_rigify},
                             {"VRM 1.0-style names", match_vrm1_names},
                             {"Unity-style (HumanBodyBones) names", match_unity}};

template <int N>
bool read_numbers(const nlohmann::json& node, const char* key, double* out) {
  if (!node.contains(key)) return false;
  const nlohmann::json& v = node[key];
  if (!v.is_array() || v.size() != static_cast<std::size_t>(N)) return false;
  for (int i = 0; i < N; ++i) {
    const nlohmann::json& e = v[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.get<double>())) return false;
    out[i] = e.get<double>();
  }
  return true;
}

// A JSON integer in [0, n).
bool node_index(const nlohmann::json& v, std::size_t n) {
  return v.is_number_integer() && v.get<std::int64_t>() >= 0 && static_cast<std::uint64_t>(v.get<std::int64_t>()) < n;
}

struct NodeTransforms {
  std::vector<Eigen::Matrix4d> local, world;
  std::vector<std::string> names;
};

NodeTransforms node_transforms(const nlohmann::json& gltf, const std::string& name) {
  if (!gltf.is_object() || !gltf.contains("nodes") || !gltf["nodes"].is_array()) {
    throw ConfigError(name + ": no nodes array (a glTF with a skinned hand has one)");
  }
  const nlohmann::json& nodes = gltf["nodes"];
  const std::size_t n = nodes.size();
  NodeTransforms t;
  t.local.resize(n);
  t.world.resize(n);
  std::vector<int> parent(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const nlohmann::json& nd = nodes[i];
    const std::string at = name + ": nodes[" + std::to_string(i) + "]";
    if (!nd.is_object()) throw ConfigError(at + ": expected an object");
    t.names.push_back(nd.contains("name") && nd["name"].is_string() ? nd["name"].get<std::string>()
                                                                    : "node" + std::to_string(i));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (nd.contains("matrix")) {
      double v[16];
      if (!read_numbers<16>(nd, "matrix", v)) throw ConfigError(at + ".matrix: expected 16 finite numbers");
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) m(r, c) = v[4 * c + r];  // column-major
      }
    } else {
      double tr[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
      if (nd.contains("translation") && !read_numbers<3>(nd, "translation", tr)) {
        throw ConfigError(at + ".translation: expected 3 finite numbers");
      }
      if (nd.contains("rotation") && !read_numbers<4>(nd, "rotation", q)) {
        throw ConfigError(at + ".rotation: expected 4 finite numbers");
      }
      if (nd.contains("scale") && !read_numbers<3>(nd, "scale", s)) {
        throw ConfigError(at + ".scale: expected 3 finite numbers");
      }
      const Quat qq{q[3], q[0], q[1], q[2]};
      if (qq.norm() < 0.5) throw ConfigError(at + ".rotation: not a rotation (norm " + format_number(qq.norm()) + ")");
      m.block<3, 3>(0, 0) = quat_to_matrix(qq) * Eigen::Vector3d(s[0], s[1], s[2]).asDiagonal();
      m.block<3, 1>(0, 3) = Eigen::Vector3d(tr[0], tr[1], tr[2]);
    }
    t.local[i] = m;
    if (nd.contains("children")) {
      const nlohmann::json& ch = nd["children"];
      if (!ch.is_array()) throw ConfigError(at + ".children: expected an array");
      for (const auto& c : ch) {
        if (!node_index(c, n)) {
          throw ConfigError(at + ".children: " + json_excerpt(c) + " is not a node index");
        }
        const auto k = c.get<std::size_t>();
        if (parent[k] >= 0) {
          throw ConfigError(at + ".children: node " + std::to_string(k) + " is also a child of nodes[" +
                            std::to_string(parent[k]) + "]");
        }
        parent[k] = static_cast<int>(i);
      }
    }
  }
  std::vector<int> state(n, 0);
  for (std::size_t s = 0; s < n; ++s) {
    std::vector<int> path;
    int i = static_cast<int>(s);
    while (i >= 0 && state[static_cast<std::size_t>(i)] == 0) {
      state[static_cast<std::size_t>(i)] = 1;
      path.push_back(i);
      i = parent[static_cast<std::size_t>(i)];
    }
    if (i >= 0 && state[static_cast<std::size_t>(i)] == 1) {
      throw ConfigError(name + ": nodes[" + std::to_string(i) + "]: the node tree has a cycle through it");
    }
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      const auto u = static_cast<std::size_t>(*it);
      t.world[u] = parent[u] >= 0 ? Eigen::Matrix4d(t.world[static_cast<std::size_t>(parent[u])] * t.local[u])
                                  : t.local[u];
      state[u] = 2;
    }
  }
  return t;
}

// The rotation of a transform's linear part (the nearest one, scale and shear removed).
Eigen::Matrix3d rotation_of(const Eigen::Matrix3d& a, const std::string& where) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0.0 || svd.singularValues().minCoeff() <= 0.0) {
    throw ConfigError(where + ": its world transform mirrors or collapses space (a negative or zero scale)");
  }
  return r;
}

}  // namespace

nlohmann::json parse_gltf(std::string_view b, const std::string& name) {
  if (!b.empty() && (b.front() == '{' || b.front() == ' ' || b.front() == '\n')) return parse_json(b, name);
  if (b.size() < 12) bad_glb(name, b.size(), "a GLB starts with a 12-byte header; the file has " + std::to_string(b.size()) + " bytes");
  if (u32(b, 0) != kGlbMagic) bad_glb(name, 0, "not a GLB (no \"glTF\" magic) and not glTF JSON");
  if (u32(b, 4) != 2) bad_glb(name, 4, "GLB version " + std::to_string(u32(b, 4)) + "; only version 2 is read");
  if (u32(b, 8) != b.size()) {
    bad_glb(name, 8, "the header's length " + std::to_string(u32(b, 8)) + " is not the file's " +
                         std::to_string(b.size()) + " bytes");
  }
  std::size_t at = 12;
  std::optional<nlohmann::json> json;
  int chunks = 0;
  while (at < b.size()) {
    if (b.size() - at < 8) bad_glb(name, at, "a chunk header needs 8 bytes, " + std::to_string(b.size() - at) + " left");
    const std::uint32_t len = u32(b, at), type = u32(b, at + 4);
    if (len > b.size() - at - 8) {
      bad_glb(name, at, "chunk length " + std::to_string(len) + " runs past the end of the file");
    }
    if (len % 4 != 0) bad_glb(name, at, "chunk length " + std::to_string(len) + " is not a multiple of 4");
    if (chunks == 0) {
      if (type != kChunkJson) bad_glb(name, at + 4, "the first chunk must be JSON");
      try {
        json = parse_json(b.substr(at + 8, len), name + " (JSON chunk at byte " + std::to_string(at + 8) + ")");
      } catch (const ConfigError& e) {
        throw ParseError(e.what());
      }
    } else if (chunks == 1) {
      if (type != kChunkBin) bad_glb(name, at + 4, "the second chunk must be BIN");
    } else {
      bad_glb(name, at, "a third chunk (GLB 2.0 has at most JSON and BIN)");
    }
    ++chunks;
    at += 8 + len;
  }
  if (!json) bad_glb(name, 12, "no JSON chunk");
  return *json;
}

Rig rig_from_gltf(const nlohmann::json& gltf, HandSide side, const std::string& name) {
  const NodeTransforms t = node_transforms(gltf, name);
  const std::size_t n = t.world.size();
  // The joints of every skin: the only nodes a name pattern may place.
  std::vector<bool> in_skin(n, false);
  if (!gltf.contains("skins") || !gltf["skins"].is_array() || gltf["skins"].empty()) {
    throw ConfigError(name + ": no skin (skins is missing or empty): rig --from reads a skinned hand");
  }
  for (std::size_t s = 0; s < gltf["skins"].size(); ++s) {
    const nlohmann::json& skin = gltf["skins"][s];
    if (!skin.is_object() || !skin.contains("joints") || !skin["joints"].is_array()) {
      throw ConfigError(name + ": skins[" + std::to_string(s) + "]: no joints array");
    }
    for (const auto& j : skin["joints"]) {
      if (!node_index(j, n)) {
        throw ConfigError(name + ": skins[" + std::to_string(s) + "].joints: " + json_excerpt(j) +
                          " is not a node index");
      }
      in_skin[j.get<std::size_t>()] = true;
    }
  }
  std::array<int, kSlots> node_of{};
  node_of.fill(-1);
  std::string method;
  const std::string s = side_name(side);
  // VRM: the humanoid's bone map names the nodes.
  const nlohmann::json* vrm1 = nullptr;
  const nlohmann::json* vrm0 = nullptr;
  if (gltf.contains("extensions") && gltf["extensions"].is_object()) {
    const nlohmann::json& ext = gltf["extensions"];
    if (ext.contains("VRMC_vrm")) vrm1 = &ext["VRMC_vrm"];
    if (ext.contains("VRM")) vrm0 = &ext["VRM"];
  }
  const auto place_vrm = [&](const std::string& bone, int node, const std::string& where) {
    if (node < 0 || static_cast<std::size_t>(node) >= n) throw ConfigError(where + ": " + std::to_string(node) + " is not a node index");
    const int sl = vrm1 ? match_vrm1_names(bone, side) : match_unity(bone, side);
    if (sl >= 0) node_of[static_cast<std::size_t>(sl)] = node;
  };
  if (vrm1) {
    method = "the VRM 1.0 humanoid (VRMC_vrm)";
    const nlohmann::json& hb = (*vrm1).value("humanoid", nlohmann::json::object()).value("humanBones", nlohmann::json::object());
    if (!hb.is_object()) throw ConfigError(name + ": VRMC_vrm.humanoid.humanBones: expected an object");
    for (auto it = hb.begin(); it != hb.end(); ++it) {
      if (!it.value().is_object() || !it.value().contains("node") || !it.value()["node"].is_number_integer()) {
        throw ConfigError(name + ": VRMC_vrm.humanoid.humanBones." + it.key() + ": expected {\"node\": index}");
      }
      place_vrm(it.key(), it.value()["node"].get<int>(), name + ": VRMC_vrm.humanoid.humanBones." + it.key() + ".node");
    }
  } else if (vrm0) {
    method = "the VRM 0.x humanoid (VRM)";
    const nlohmann::json& hb = (*vrm0).value("humanoid", nlohmann::json::object()).value("humanBones", nlohmann::json::array());
    if (!hb.is_array()) throw ConfigError(name + ": VRM.humanoid.humanBones: expected an array");
    for (std::size_t i = 0; i < hb.size(); ++i) {
      const nlohmann::json& e = hb[i];
      const std::string where = name + ": VRM.humanoid.humanBones[" + std::to_string(i) + "]";
      if (!e.is_object() || !e.contains("bone") || !e["bone"].is_string() || !e.contains("node") ||
          !e["node"].is_number_integer()) {
        throw ConfigError(where + ": expected {\"bone\": name, \"node\": index}");
      }
      place_vrm(e["bone"].get<std::string>(), e["node"].get<int>(), where);
    }
  } else {
    // The first pattern that places every required bone; else the best one's gaps are reported.
    std::array<int, kSlots> best{};
    best.fill(-1);
    int best_count = -1;
    std::string best_label;
    for (const Pattern& p : kPatterns) {
      std::array<int, kSlots> got{};
      got.fill(-1);
      for (std::size_t i = 0; i < n; ++i) {
        if (!in_skin[i]) continue;
        const int sl = p.match(t.names[i], side);
        if (sl < 0 || !usable(sl)) continue;
        int& g = got[static_cast<std::size_t>(sl)];
        if (g >= 0) {
          throw ConfigError(name + ": skin joints '" + t.names[static_cast<std::size_t>(g)] + "' and '" + t.names[i] +
                            "' are both the " + s + " " + slot_name(sl) + " by " + p.label);
        }
        g = static_cast<int>(i);
      }
      int count = 0;
      bool complete = true;
      for (int k = 0; k < kSlots; ++k) {
        if (got[static_cast<std::size_t>(k)] >= 0) ++count;
        if (required(k) && got[static_cast<std::size_t>(k)] < 0) complete = false;
      }
      if (complete) {
        best = got;
        best_label = p.label;
        best_count = count;
        break;
      }
      if (count > best_count) {
        best = got;
        best_count = count;
        best_label = p.label;
      }
    }
    node_of = best;
    method = best_label;
  }
  std::string missing;
  int n_missing = 0;
  for (int k = 0; k < kSlots; ++k) {
    if (required(k) && node_of[static_cast<std::size_t>(k)] < 0) {
      missing += (missing.empty() ? "" : ", ") + slot_name(k);
      ++n_missing;
    }
  }
  if (n_missing > 0) {
    throw ConfigError(name + ": could not place " + std::to_string(n_missing) + " bone(s) of the " + s +
                      " hand: " + missing + " (closest: " + (method.empty() ? "no pattern" : method) +
                      "; docs/rigs.md lists the names rig --from accepts)");
  }
  // Rest pose relative to the hand bone.
  const int root_node = node_of[kWristSlot];
  const Eigen::Matrix4d& wr = t.world[static_cast<std::size_t>(root_node)];
  const Eigen::Matrix3d root_rot = rotation_of(wr.block<3, 3>(0, 0), name + ": node '" + t.names[static_cast<std::size_t>(root_node)] + "'");
  std::array<Eigen::Matrix3d, kSlots> rot;
  std::array<Eigen::Vector3d, kSlots> pos;
  for (int k = 0; k < kSlots; ++k) {
    const int nd = node_of[static_cast<std::size_t>(k)];
    if (nd < 0) continue;
    const Eigen::Matrix4d& w = t.world[static_cast<std::size_t>(nd)];
    rot[static_cast<std::size_t>(k)] =
        root_rot.transpose() * rotation_of(w.block<3, 3>(0, 0), name + ": node '" + t.names[static_cast<std::size_t>(nd)] + "'");
    pos[static_cast<std::size_t>(k)] = root_rot.transpose() * (w.block<3, 1>(0, 3) - wr.block<3, 1>(0, 3));
  }
  Rig rig;
  {
    std::string stem = name;
    if (const auto slash = stem.find_last_of("/\\"); slash != std::string::npos) stem = stem.substr(slash + 1);
    if (const auto dot = stem.rfind('.'); dot != std::string::npos && dot > 0) stem = stem.substr(0, dot);
    rig.name = stem + "-" + s;
  }
  rig.description = "the " + s + " hand of " + name + "'s skin, bones placed by " + method + " (rig --from)";
  rig.side = side;
  rig.handedness = "right";
  rig.metres_per_unit = 1.0;
  // Palm axes from the rest pose: fingers from the wrist to the middle knuckle, the thumb's side
  // from the pinky's knuckle to the index's, the back of the hand from the two and the side.
  const Eigen::Vector3d f = (pos[static_cast<std::size_t>(slot(2, 1))] - pos[kWristSlot]).normalized();
  Eigen::Vector3d th = pos[static_cast<std::size_t>(slot(1, 1))] - pos[static_cast<std::size_t>(slot(4, 1))];
  th = (th - th.dot(f) * f).normalized();
  rig.fingers = f;
  rig.thumb = th;
  rig.back = (side == HandSide::kLeft ? -1.0 : 1.0) * f.cross(th);
  {
    const Eigen::Vector3d d = rot[static_cast<std::size_t>(slot(2, 1))].transpose() *
                              (pos[static_cast<std::size_t>(slot(2, 2))] - pos[static_cast<std::size_t>(slot(2, 1))]);
    int a = 0;
    d.cwiseAbs().maxCoeff(&a);
    rig.bone_axis = std::string(d(a) < 0.0 ? "-" : "+") + static_cast<char>('X' + a);
  }
  // Joints: the hand, then each finger's placed bones in order, each the child of the one before.
  std::array<int, kSlots> joint_of{};
  joint_of.fill(-1);
  const auto add = [&](int k, int parent_slot) {
    const int nd = node_of[static_cast<std::size_t>(k)];
    RigJoint j;
    j.name = t.names[static_cast<std::size_t>(nd)];
    const auto uk = static_cast<std::size_t>(k);
    if (parent_slot < 0) {
      // The root keeps its own local rest transform (a skinned mesh sets it as it is).
      const Eigen::Matrix4d& l = t.local[static_cast<std::size_t>(nd)];
      j.rotation = matrix_to_quat(rotation_of(l.block<3, 3>(0, 0), name + ": node '" + j.name + "'"));
      j.translation = l.block<3, 1>(0, 3);
      j.drive = RigDrive::kPalm;
    } else {
      const auto up = static_cast<std::size_t>(parent_slot);
      j.parent = joint_of[up];
      j.rotation = matrix_to_quat(rot[up].transpose() * rot[uk]);
      j.translation = rot[up].transpose() * (pos[uk] - pos[up]);
      const int f_ = (k - 1) / kParts, p_ = (k - 1) % kParts;
      j.drive = p_ == 0 ? RigDrive::kPalm : p_ == 4 ? RigDrive::kParent : RigDrive::kJoint;
      if (j.drive == RigDrive::kJoint) j.source = f_ * kJointsPerFinger + (p_ - 1);
    }
    joint_of[uk] = static_cast<int>(rig.joints.size());
    rig.joints.push_back(std::move(j));
  };
  add(kWristSlot, -1);
  for (int fi = 0; fi < kSkeletonFingers; ++fi) {
    int parent = kWristSlot;
    for (int p = 0; p < kParts; ++p) {
      const int k = slot(fi, p);
      if (!usable(k) || node_of[static_cast<std::size_t>(k)] < 0) continue;
      add(k, parent);
      parent = k;
    }
  }
  finish_rig(rig, name);
  return rig;
}

Rig load_gltf_rig(const std::string& path, HandSide side) {
  const std::string bytes = read_file(path, kGltfReadLimit);
  return rig_from_gltf(parse_gltf(bytes, path), side, path);
}

}  // namespace handretarget
