// handretarget-predict retarget and rig: angles onto another hand's rig, and rig files from a
// glTF skin or a standard joint set (docs/rigs.md). Thin: the rig layer does the work.
#pragma once

#include <string>

#include "common/cli.h"
#include "handretarget/rig/rig.h"

namespace handretarget::app {

// --rig NAME|FILE, --side left|right, --local: shared by retarget and csv.
struct RigOptions {
  std::string rig;
  std::string side;  // "" = left, or a rig file's own side
  bool local = false;
};
void define_rig_options(CLI::App& cmd, RigOptions& o, bool required);
// The rig (a ConfigError names --rig) and the form of the poses.
Rig resolve_rig_option(const RigOptions& o);
inline PoseForm pose_form(const RigOptions& o) { return o.local ? PoseForm::kLocal : PoseForm::kRoot; }
// The rig file named by --rig, if it is a file (for the output-path checks), else "".
std::string rig_file_of(const RigOptions& o);

struct RetargetArgs {
  RigOptions rig;
  std::string in, out;
};
void define_retarget(CLI::App& cmd, RetargetArgs& a);
int run_retarget(const RetargetArgs& a);

struct RigArgs {
  std::string from, standard, side = "left", name, out;
};
void define_rig(CLI::App& cmd, RigArgs& a);
int run_rig(const RigArgs& a);

}  // namespace handretarget::app
