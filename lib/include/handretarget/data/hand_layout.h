// The hand layout: which fingers a recording has, and the names and order of its joint angles.
//
// Angles are ordered finger-major as the Unity logger writes them: for each finger in layout
// order (a subsequence of Thumb, Index, Middle, Ring, Pinky), joints 1..3 (proximal 01,
// intermediate 02, distal 03), axes x, y, z. Column names are "Joint{1,2,3}{T,I,M,R,P}{x,y,z}".
// The layout comes from the CSV header and is stored in the model file; nothing assumes 45.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace handretarget {

inline constexpr int kJointsPerFinger = 3;
inline constexpr int kAnglesPerJoint = 3;
inline constexpr int kAnglesPerFinger = kJointsPerFinger * kAnglesPerJoint;
inline constexpr int kGloveInputs = 4;
// Glove input columns in model-input order.
inline const std::vector<std::string> kInputColumns = {"ThumbClosure", "IndexClosure",
                                                        "MiddleClosure", "ThumbAbduction"};

class HandLayout {
 public:
  HandLayout() = default;
  // letters: a subsequence of "TIMRP" in that order, e.g. "TIM" or "TIMRP"; ConfigError otherwise.
  static HandLayout from_letters(const std::string& letters);
  static HandLayout five_fingers() { return from_letters("TIMRP"); }

  const std::string& letters() const { return letters_; }
  int n_fingers() const { return static_cast<int>(letters_.size()); }
  int n_joints() const { return n_fingers() * kJointsPerFinger; }
  int n_angles() const { return n_fingers() * kAnglesPerFinger; }

  // "Joint2Iy" for angle index i.
  std::string angle_column(int i) const;
  std::vector<std::string> angle_columns() const;
  // "Index02" for joint index j (0-based, finger-major).
  std::string joint_name(int j) const;
  std::vector<std::string> joint_names() const;
  // "thumb", "index", ... for finger index f.
  std::string finger_name(int f) const;
  int finger_of_angle(int i) const { return i / kAnglesPerFinger; }

  nlohmann::json to_json() const;
  static HandLayout from_json(const nlohmann::json& j);
  friend bool operator==(const HandLayout&, const HandLayout&) = default;

 private:
  std::string letters_;
};

}  // namespace handretarget
