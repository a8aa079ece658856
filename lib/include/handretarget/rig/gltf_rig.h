// A rig read from a glTF skin (.glb, .vrm, .gltf): which skin joints are the hand's bones, their
// rest pose, and the palm's axes measured from it. docs/rigs.md lists the names each pattern
// accepts and what is refused.
//
// Bones are placed by the VRM humanoid extension when the file has one (VRMC_vrm for VRM 1.0, VRM
// for 0.x), else by the first name pattern that places all 15 driven bones among the skin's
// joints: WebXR hand joints, Mixamo, Rigify, Unity-style (HumanBodyBones names). Each placed bone's
// parent is the previous placed bone of its finger (the metacarpal, else the hand), whatever the
// node tree says, and its bind pose is the node's rest transform (its world transform in the
// default scene, taken relative to the hand bone). ConfigError naming the file and every bone
// that could not be placed; ParseError with the byte offset for a malformed GLB.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/rig/rig.h"

namespace handretarget {

// A GLB or glTF is read up to 256 MiB (an avatar with textures is tens of MiB).
inline constexpr ReadLimit kGltfReadLimit{"a glTF/GLB file", 256ull << 20, 0};

// The JSON of a glTF: from a GLB (header "glTF", version 2, its length, a JSON chunk first, then at
// most a BIN chunk) or from JSON text. ParseError "<name>: byte 12: ..." for a bad container.
nlohmann::json parse_gltf(std::string_view bytes, const std::string& name);

// The hand rig of a glTF's skin for the given side. name: the file, for messages and the rig's
// name.
Rig rig_from_gltf(const nlohmann::json& gltf, HandSide side, const std::string& name);
// The file (bounded read), parse_gltf, rig_from_gltf.
Rig load_gltf_rig(const std::string& path, HandSide side);

}  // namespace handretarget
