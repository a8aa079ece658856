// Retargeting cost: one row of 45 angles applied to each shipped rig (RigApplier::apply, which
// allocates nothing), the per-frame work of `retarget`, `csv --rig` and a rig-driven hand.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "handretarget/rig/rig.h"

namespace hr = handretarget;

namespace {

void BM_RetargetRig(benchmark::State& state, const char* kind) {
  const hr::Rig rig = hr::resolve_rig(kind, hr::HandSide::kLeft, true, "--rig");
  const hr::RigApplier applier(rig, hr::HandLayout::five_fingers());
  hr::RigPose pose = hr::make_pose(rig);
  Eigen::VectorXd angles(45);
  for (int i = 0; i < 45; ++i) angles(i) = 7.0 * i - 150.0;
  for (auto _ : state) {
    applier.apply(angles.data(), pose);
    benchmark::DoNotOptimize(pose.rotation.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::to_string(rig.n_joints()) + " joints");
}

BENCHMARK_CAPTURE(BM_RetargetRig, openxr, "openxr");
BENCHMARK_CAPTURE(BM_RetargetRig, xr_hands, "xr-hands");
BENCHMARK_CAPTURE(BM_RetargetRig, webxr_generic_hand, "webxr-generic-hand");
BENCHMARK_CAPTURE(BM_RetargetRig, vrm1, "vrm1");

}  // namespace
