#include "rig_commands.h"

#include <cstdio>

#include "handretarget/core/file_io.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/data/csv.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/rig/gltf_rig.h"

namespace handretarget::app {
namespace {

HandSide side_of(const std::string& s) { return s == "right" ? HandSide::kRight : HandSide::kLeft; }

std::string kinds_text(const std::vector<std::string>& kinds) {
  std::string t;
  for (std::size_t i = 0; i < kinds.size(); ++i) t += (i == 0 ? "" : i + 1 == kinds.size() ? " or " : ", ") + kinds[i];
  return t;
}

}  // namespace

void define_rig_options(CLI::App& cmd, RigOptions& o, bool required) {
  CLI::Option* rig = cmd.add_option("--rig", o.rig,
                                    "the rig to drive: a shipped one (" + kinds_text(shipped_rig_kinds()) +
                                        ") or a rig file (a path with a '/' or ending in .json; docs/rigs.md)")
                         ->type_name("NAME|FILE");
  if (required) rig->required();
  cmd.add_option("--side", o.side,
                 "the hand the rig is: left (default) or right; a right hand takes the mirrored angles. With a rig "
                 "file, the file's side unless given (and then it must agree)")
      ->check(CLI::IsMember({"left", "right"}))
      ->type_name("left|right");
  cmd.add_flag("--local", o.local,
               "write each joint's rotation relative to its parent (<joint>.qx,.qy,.qz,.qw), what a skinned mesh's "
               "bones take, instead of position and rotation relative to the root");
}

std::string rig_file_of(const RigOptions& o) {
  const bool file = o.rig.find('/') != std::string::npos || o.rig.find('\\') != std::string::npos ||
                    (o.rig.size() > 5 && o.rig.compare(o.rig.size() - 5, 5, ".json") == 0);
  return file ? o.rig : std::string();
}

Rig resolve_rig_option(const RigOptions& o) {
  return resolve_rig(o.rig, side_of(o.side), !o.side.empty(), "--rig");
}

void define_retarget(CLI::App& cmd, RetargetArgs& a) {
  define_rig_options(cmd, a.rig, true);
  cmd.add_option("--in", a.in, "angle rows: a logger CSV or the output of csv (its joint angle columns)")
      ->required()
      ->type_name("ANGLES.csv");
  cmd.add_option("--out", a.out, "the poses, one row per input row (never one of the inputs)")
      ->required()
      ->type_name("POSES.csv");
}

int run_retarget(const RetargetArgs& a) {
  std::vector<PathArg> inputs = {{"--in", a.in}};
  if (const std::string f = rig_file_of(a.rig); !f.empty()) inputs.push_back({"--rig", f});
  require_distinct_outputs(inputs, {{"--out", a.out}});
  check_output_file({"--out", a.out});
  const Rig rig = resolve_rig_option(a.rig);
  CsvOptions csv;
  csv.allow_missing_abduction = true;  // only the angles are used
  const Recording rec = load_recording(a.in, csv);
  const RigApplier applier(rig, rec.layout);
  write_file_atomically(a.out, rig_poses_csv(applier, rec.angles, pose_form(a.rig)));
  std::printf("retargeted %ld rows (%s layout) onto %s (%d joints, %s hand, %s); wrote %s\n", rec.rows(),
              rec.layout.letters().c_str(), rig.name.c_str(), rig.n_joints(), side_name(rig.side),
              a.rig.local ? "local rotations" : "root-relative poses", a.out.c_str());
  return 0;
}

void define_rig(CLI::App& cmd, RigArgs& a) {
  CLI::Option* from = cmd.add_option("--from", a.from,
                                     "a skinned glTF/GLB/VRM: its hand bones by the VRM humanoid, else by name "
                                     "(WebXR, Mixamo, Rigify, Unity-style; docs/rigs.md)")
                          ->type_name("AVATAR.glb");
  CLI::Option* standard =
      cmd.add_option("--standard", a.standard,
                     "a standard joint set on our skeleton's flat open hand: " + kinds_text(standard_rig_kinds()))
          ->check(CLI::IsMember(standard_rig_kinds()))
          ->type_name("KIND");
  from->excludes(standard);
  cmd.add_option("--side", a.side, "which hand: left or right")
      ->capture_default_str()
      ->check(CLI::IsMember({"left", "right"}))
      ->type_name("left|right");
  cmd.add_option("--name", a.name, "the rig's name in the file (default: the file's stem and the side)")
      ->type_name("NAME");
  cmd.add_option("--out", a.out, "the rig file to write (never the input)")->required()->type_name("RIG.json");
}

int run_rig(const RigArgs& a) {
  if (a.from.empty() == a.standard.empty()) throw cli::UsageError("rig: give one of --from or --standard");
  std::vector<PathArg> inputs;
  if (!a.from.empty()) inputs.push_back({"--from", a.from});
  require_distinct_outputs(inputs, {{"--out", a.out}});
  check_output_file({"--out", a.out});
  Rig rig = a.from.empty() ? standard_rig(a.standard, side_of(a.side), HandSkeleton::adult())
                           : load_gltf_rig(a.from, side_of(a.side));
  if (!a.name.empty()) rig.name = a.name;
  const std::string text = rig_file_text(rig);
  // What is written must read back: the same strict loader --rig uses.
  rig_from_json(parse_json(text, a.out), a.out);
  write_file_atomically(a.out, text);
  std::printf("wrote %s: rig %s, %d joints, %s hand (%s)\n", a.out.c_str(), rig.name.c_str(), rig.n_joints(),
              side_name(rig.side), rig.description.c_str());
  return 0;
}

}  // namespace handretarget::app
