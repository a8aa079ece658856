#include "handretarget/data/hand_layout.h"

#include <string_view>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/quote.h"

namespace handretarget {

namespace {

constexpr std::string_view kAllLetters = "TIMRP";
constexpr std::string_view kAxes = "xyz";
const char* const kFingerNames[] = {"thumb", "index", "middle", "ring", "pinky"};
const char* const kFingerTitles[] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};

int letter_rank(char c) {
  const auto pos = kAllLetters.find(c);
  return pos == std::string_view::npos ? -1 : static_cast<int>(pos);
}

void check_index(const char* what, int i, int n) {
  if (i < 0 || i >= n) {
    throw ShapeError("HandLayout::" + std::string(what) + ": index " + std::to_string(i) +
                     " is outside [0, " + std::to_string(n) + ")");
  }
}

}  // namespace

HandLayout HandLayout::from_letters(const std::string& letters) {
  if (letters.empty()) {
    throw ConfigError("hand layout: letters is empty; expected a subsequence of \"TIMRP\"");
  }
  int last = -1;
  for (char c : letters) {
    const int rank = letter_rank(c);
    if (rank < 0) {
      throw ConfigError("hand layout: letters " + quote_excerpt(letters, '"') + " has " + quote_excerpt(std::string(1, c)) +
                        "; expected a subsequence of \"TIMRP\" (Thumb, Index, Middle, Ring, Pinky)");
    }
    if (rank <= last) {
      throw ConfigError("hand layout: letters " + quote_excerpt(letters, '"') +
                        " must be a subsequence of \"TIMRP\": each finger once, in that order");
    }
    last = rank;
  }
  HandLayout layout;
  layout.letters_ = letters;
  return layout;
}

std::string HandLayout::angle_column(int i) const {
  check_index("angle_column", i, n_angles());
  const int finger = i / kAnglesPerFinger;
  const int joint = (i % kAnglesPerFinger) / kAnglesPerJoint;
  const int axis = i % kAnglesPerJoint;
  std::string name = "Joint";
  name += static_cast<char>('1' + joint);
  name += letters_[finger];
  name += kAxes[axis];
  return name;
}

std::vector<std::string> HandLayout::angle_columns() const {
  std::vector<std::string> out;
  out.reserve(n_angles());
  for (int i = 0; i < n_angles(); ++i) out.push_back(angle_column(i));
  return out;
}

std::string HandLayout::joint_name(int j) const {
  check_index("joint_name", j, n_joints());
  const int finger = j / kJointsPerFinger;
  const int joint = j % kJointsPerFinger;
  return std::string(kFingerTitles[letter_rank(letters_[finger])]) + "0" +
         static_cast<char>('1' + joint);
}

std::vector<std::string> HandLayout::joint_names() const {
  std::vector<std::string> out;
  out.reserve(n_joints());
  for (int j = 0; j < n_joints(); ++j) out.push_back(joint_name(j));
  return out;
}

std::string HandLayout::finger_name(int f) const {
  check_index("finger_name", f, n_fingers());
  return kFingerNames[letter_rank(letters_[f])];
}

nlohmann::json HandLayout::to_json() const {
  // n_angles is redundant; it is there for people reading a model file, and checked on load.
  return {{"letters", letters_}, {"n_angles", n_angles()}};
}

HandLayout HandLayout::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("hand layout: expected a JSON object like {\"letters\": \"TIMRP\"}");
  const auto it = j.find("letters");
  if (it == j.end() || !it->is_string()) {
    throw ConfigError("hand layout: key 'letters' must be a string such as \"TIMRP\"");
  }
  HandLayout layout = from_letters(it->get<std::string>());
  const auto n = j.find("n_angles");
  if (n != j.end()) {
    if (!n->is_number_integer() || n->get<long long>() != layout.n_angles()) {
      throw ConfigError("hand layout: key 'n_angles' is " + json_excerpt(*n) + " but letters \"" +
                        layout.letters() + "\" give " + std::to_string(layout.n_angles()));
    }
  }
  for (const auto& [key, value] : j.items()) {
    (void)value;
    if (key != "letters" && key != "n_angles") {
      throw ConfigError("hand layout: unknown key " + quote_excerpt(key) + " (expected 'letters', 'n_angles')");
    }
  }
  return layout;
}

}  // namespace handretarget
