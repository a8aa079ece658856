// The shipped rigs (rigs/*.json, built in by lib/src/rig/sources.cmake), --rig values and the
// POSES.csv form.
#include <charconv>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/rig/rig.h"
#include "shipped_rigs_data.h"

namespace handretarget {
namespace {

void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v + 0.0);  // + 0.0: no "-0"
  out.append(buf, r.ptr);
}

}  // namespace

const std::vector<std::string>& shipped_rig_kinds() {
  static const std::vector<std::string> kinds = [] {
    std::vector<std::string> k;
    for (const ShippedRig& r : kShippedRigs) {
      if (r.name == nullptr) break;
      const std::string n = r.name;
      const std::string kind = n.substr(0, n.rfind('-'));
      if (k.empty() || k.back() != kind) k.push_back(kind);
    }
    return k;
  }();
  return kinds;
}

std::string shipped_rig_text(const std::string& kind, HandSide side) {
  const std::string want = kind + "-" + side_name(side);
  for (const ShippedRig& r : kShippedRigs) {
    if (r.name != nullptr && want == r.name) return r.text;
  }
  std::string list;
  for (const auto& k : shipped_rig_kinds()) list += (list.empty() ? "" : ", ") + k;
  throw ConfigError("rig '" + kind + "': not a shipped rig (" + list + ") nor a rig file (a path with a '/' or "
                    "ending in .json)");
}

Rig resolve_rig(const std::string& value, HandSide side, bool side_given, const std::string& option) {
  const bool file = value.find('/') != std::string::npos || value.find('\\') != std::string::npos ||
                    (value.size() > 5 && value.compare(value.size() - 5, 5, ".json") == 0);
  if (!file) {
    try {
      const std::string text = shipped_rig_text(value, side);
      return rig_from_json(parse_json(text, "rigs/" + value + "-" + side_name(side) + ".json"),
                           "rigs/" + value + "-" + side_name(side) + ".json");
    } catch (const ConfigError& e) {
      throw ConfigError(option + " " + value + ": " + e.what());
    }
  }
  Rig rig = load_rig(value);
  if (side_given && rig.side != side) {
    throw ConfigError(option + " " + value + ": the rig is a " + side_name(rig.side) + " hand, but --side is " +
                      side_name(side));
  }
  return rig;
}

std::string rig_poses_header(const Rig& rig, PoseForm form) {
  std::string h = "frame";
  const char* const root_cols[] = {".px", ".py", ".pz", ".qx", ".qy", ".qz", ".qw"};
  const char* const local_cols[] = {".qx", ".qy", ".qz", ".qw"};
  for (const RigJoint& j : rig.joints) {
    if (form == PoseForm::kRoot) {
      for (const char* c : root_cols) h += "," + j.name + c;
    } else {
      for (const char* c : local_cols) h += "," + j.name + c;
    }
  }
  return h + "\n";
}

void append_rig_pose_row(std::string& out, long frame, const RigPose& pose, PoseForm form) {
  out += std::to_string(frame);
  for (std::size_t i = 0; i < pose.rotation.size(); ++i) {
    const Quat& q = form == PoseForm::kRoot ? pose.rotation[i] : pose.local[i];
    if (form == PoseForm::kRoot) {
      for (int a = 0; a < 3; ++a) {
        out += ',';
        append_number(out, pose.position[i](a));
      }
    }
    for (double v : {q.x, q.y, q.z, q.w}) {
      out += ',';
      append_number(out, v);
    }
  }
  out += '\n';
}

std::string rig_poses_csv(const RigApplier& applier, const Eigen::MatrixXd& angles_deg, PoseForm form) {
  const int n = applier.layout().n_angles();
  if (angles_deg.cols() != n) {
    throw_shape_error("rig_poses_csv", "angles", Shape{angles_deg.rows(), angles_deg.cols()}, "layout", Shape{1, n},
                      "the layout's angle columns");
  }
  std::string out = rig_poses_header(applier.rig(), form);
  RigPose pose = make_pose(applier.rig());
  Eigen::VectorXd row(n);
  for (Index i = 0; i < angles_deg.rows(); ++i) {
    row = angles_deg.row(i).transpose();
    applier.apply(row.data(), pose);
    append_rig_pose_row(out, static_cast<long>(i), pose, form);
  }
  return out;
}

}  // namespace handretarget
