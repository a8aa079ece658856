// handretarget-predict retarget and rig as programs: the shipped rigs are what `rig --standard`
// writes, POSES.csv's layout, and one-line refusals.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include "apps/run_app.h"
#include "handretarget/core/file_io.h"
#include "support/scratch_dir.h"

using namespace handretarget;
using handretarget::test::predict_bin;
using handretarget::test::run_app;

namespace {

const std::string kSource = HANDRETARGET_SOURCE_DIR;

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

}  // namespace

TEST_CASE("rig --standard writes exactly the shipped openxr, xr-hands and vrm1 files", "[apps][rig]") {
  test::ScratchDir dir("rig-standard");
  for (const char* kind : {"openxr", "xr-hands", "vrm1"}) {
    for (const char* side : {"left", "right"}) {
      const std::string out = dir / (std::string(kind) + "-" + side + ".json");
      const auto r = run_app(predict_bin(), {"rig", "--standard", kind, "--side", side, "--out", out});
      INFO(r.err);
      REQUIRE(r.code == 0);
      CHECK(read_file(out) == read_file(kSource + "/rigs/" + kind + "-" + side + ".json"));
    }
  }
}

TEST_CASE("retarget writes a frame column and 7 columns per joint, one row per input row", "[apps][rig]") {
  test::ScratchDir dir("retarget");
  const std::string in = kSource + "/data/sample-3f.csv";
  const std::string out = dir / "poses.csv", local = dir / "local.csv";
  auto r = run_app(predict_bin(), {"retarget", "--rig", "openxr", "--side", "right", "--in", in, "--out", out});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::StartsWith("retargeted 400 rows (TIM layout) onto openxr-right (26 joints, right hand"));
  const std::string poses = read_file(out);
  CHECK(count_lines(poses) == 401);
  const std::string header = poses.substr(0, poses.find('\n'));
  CHECK_THAT(header, Catch::StartsWith("frame,XR_HAND_JOINT_PALM_EXT.px,XR_HAND_JOINT_PALM_EXT.py,"
                                       "XR_HAND_JOINT_PALM_EXT.pz,XR_HAND_JOINT_PALM_EXT.qx,XR_HAND_JOINT_PALM_EXT.qy,"
                                       "XR_HAND_JOINT_PALM_EXT.qz,XR_HAND_JOINT_PALM_EXT.qw,XR_HAND_JOINT_WRIST_EXT.px"));
  int commas = 0;
  for (char c : header) commas += c == ',';
  CHECK(commas == 26 * 7);
  CHECK_THAT(poses.substr(poses.find('\n') + 1, 2), Catch::Equals("0,"));

  r = run_app(predict_bin(), {"retarget", "--rig", "vrm1", "--local", "--in", in, "--out", local});
  REQUIRE(r.code == 0);
  const std::string l = read_file(local);
  CHECK_THAT(l.substr(0, l.find('\n')), Catch::StartsWith("frame,leftHand.qx,leftHand.qy,leftHand.qz,leftHand.qw,"
                                                          "leftThumbMetacarpal.qx"));
  CHECK(count_lines(l) == 401);
}

TEST_CASE("retarget and rig refuse in one line: an output that is the input, a bad rig, a GLB without a skin",
          "[apps][rig]") {
  test::ScratchDir dir("retarget-bad");
  const std::string in = dir / "angles.csv";
  {
    std::ofstream(in) << read_file(kSource + "/data/sample-3f.csv");
  }
  auto r = run_app(predict_bin(), {"retarget", "--rig", "openxr", "--in", in, "--out", in});
  CHECK(r.code == 1);
  CHECK(one_line(r.err));
  CHECK_THAT(r.err, Catch::Contains("refusing to overwrite an input"));

  const std::string rig = dir / "bad-rig.json";
  {
    std::string text = read_file(kSource + "/rigs/openxr-left.json");
    const std::string from = "\"parent\":\"XR_HAND_JOINT_INDEX_PROXIMAL_EXT\"";
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), "\"parent\":\"XR_HAND_JOINT_INDEX_PROX\"");
    std::ofstream(rig) << text;
  }
  r = run_app(predict_bin(), {"retarget", "--rig", rig, "--in", in, "--out", dir / "p.csv"});
  CHECK(r.code == 1);
  CHECK(one_line(r.err));
  CHECK_THAT(r.err, Catch::Contains(rig + ": joint 'XR_HAND_JOINT_INDEX_INTERMEDIATE_EXT' (joints[8]): parent "
                                          "'XR_HAND_JOINT_INDEX_PROX' is not a joint of the rig"));
  r = run_app(predict_bin(), {"retarget", "--rig", "openxr-typo", "--in", in, "--out", dir / "p.csv"});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("not a shipped rig (openxr, xr-hands"));

  const std::string glb = dir / "no-skin.gltf";
  {
    std::ofstream(glb) << R"({"asset": {"version": "2.0"}, "nodes": [{"name": "wrist"}]})";
  }
  r = run_app(predict_bin(), {"rig", "--from", glb, "--out", dir / "r.json"});
  CHECK(r.code == 1);
  CHECK(one_line(r.err));
  CHECK_THAT(r.err, Catch::Contains(glb + ": no skin"));
  CHECK_FALSE(std::ifstream(dir / "r.json").good());
}

TEST_CASE("csv --rig writes the predictions' poses: the same file as retarget on csv's angles", "[apps][rig]") {
  test::ScratchDir dir("csv-rig");
  const std::string model = kSource + "/tests/io/fixtures/fcnn_v1.hrm", in = kSource + "/data/sample-3f.csv";
  const std::string angles = dir / "angles.csv", poses = dir / "poses.csv", again = dir / "again.csv";
  auto r = run_app(predict_bin(), {"csv", "--model", model, "--in", in, "--out", angles, "--rig", "xr-hands", "--side",
                                   "right", "--local", "--poses", poses});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("; xr-hands-right poses (right hand) in " + poses));
  r = run_app(predict_bin(), {"retarget", "--rig", "xr-hands", "--side", "right", "--local", "--in", angles, "--out", again});
  REQUIRE(r.code == 0);
  CHECK(read_file(poses) == read_file(again));
  CHECK(count_lines(read_file(poses)) == 401);
  // --rig without --poses, and --mirror with --rig, are usage errors.
  r = run_app(predict_bin(), {"csv", "--model", model, "--in", in, "--out", angles, "--rig", "openxr"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--rig and --poses go together"));
  r = run_app(predict_bin(), {"csv", "--model", model, "--in", in, "--out", angles, "--rig", "openxr", "--poses", poses,
                              "--mirror"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("would mirror twice"));
  r = run_app(predict_bin(), {"csv", "--model", model, "--in", in, "--out", angles, "--side", "right"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--side and --local describe the --rig poses"));
}
