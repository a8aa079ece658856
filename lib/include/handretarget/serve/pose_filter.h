// Post-processing of a stream of predicted poses: a One Euro filter per joint on the rotation
// (Casiez, Roussel, Vogel, "1 Euro Filter", CHI 2012) and left/right mirroring.
//
// The filter works on each joint's unit quaternion, never on the Euler triple: a triple jumps by
// 360 deg at +-180 and by up to 180 deg in y and z near x = +-90 (the gimbal) while the rotation
// barely moves, and a low-pass over those jumps would sweep the joint through poses the hand
// never took. Per joint and frame, with dt the time since the previous frame:
//   q      the new rotation, sign chosen so that dot(q, q_prev_hat) >= 0 (q and -q are one rotation)
//   w      = 2 log(q_prev_hat^-1 q) / dt             angular velocity, rad/s (a 3-vector)
//   w_hat  = w_hat_prev + a(dt, d_cutoff) (w - w_hat_prev)
//   fc     = min_cutoff + beta |w_hat|                Hz: the cut-off rises with speed
//   q_hat  = slerp(q_prev_hat, q, a(dt, fc))
// with a(dt, fc) = 1 / (1 + tau / dt), tau = 1 / (2 pi fc): the paper's smoothing factor. The
// first frame (and the first after reset()) passes through unchanged. A frame whose time is not
// at least kMinTimeStepS (data/csv.h) after the previous one's (two requests in one socket read,
// a repeated timestamp) is taken to follow it by the last such interval seen, 1/20 s (the glove
// logger's rate) before any.
// docs/prediction.md has the measured effect on the real recordings and the recommended setting.
#pragma once

#include <string>
#include <vector>

#include "handretarget/data/csv.h"
#include "handretarget/data/rotation.h"

namespace handretarget {

// The glove logger writes one row every 0.05 s: the frame interval assumed without timestamps.
inline constexpr double kDefaultFrameIntervalS = 0.05;

struct OneEuroOptions {
  double min_cutoff_hz = 1.0;  // cut-off at rest: lower = steadier, more lag when slow
  double beta = 0.0;           // Hz per rad/s of joint speed: higher = less lag when fast
  double d_cutoff_hz = 1.0;    // cut-off of the speed estimate itself (the paper's d_cutoff)
};

// The accepted ranges (the CLIs and the C# runtime check the same): min_cutoff in
// [kMinCutoffLo, kMinCutoffHi] Hz, beta in [0, kBetaHi], d_cutoff in [kMinCutoffLo, kMinCutoffHi].
inline constexpr double kMinCutoffLo = 1e-3;
inline constexpr double kMinCutoffHi = 1000.0;
inline constexpr double kBetaHi = 1000.0;
// ConfigError naming `what` (e.g. "--smooth") and the ranges if a value is outside them or NaN.
void validate(const OneEuroOptions& o, const std::string& what);
// "MIN_CUTOFF,BETA" (two numbers, e.g. "1,0.3") -> options with the default d_cutoff;
// ConfigError naming `what` and the expected form and ranges otherwise.
OneEuroOptions parse_one_euro(const std::string& text, const std::string& what);

// One stream's filter over n_joints rotations, allocation-free after construction.
class OneEuroPoseFilter {
 public:
  OneEuroPoseFilter(int n_joints, const OneEuroOptions& options);  // validate()s the options

  // angles: 3 * n_joints Unity Euler degrees, joint-major, filtered in place (canonical triples,
  // (-180, 180]); time_s: the frame's time in seconds.
  void apply(float* angles, double time_s);
  // Forgets the state: the next frame passes through.
  void reset();
  const OneEuroOptions& options() const { return options_; }

 private:
  struct Joint {
    Quat q;                                 // filtered rotation
    double wx = 0.0, wy = 0.0, wz = 0.0;    // filtered angular velocity, rad/s
  };
  OneEuroOptions options_;
  std::vector<Joint> joints_;
  double last_time_ = 0.0;
  double last_dt_ = kDefaultFrameIntervalS;
  bool started_ = false;
};

// What a stream does to each reply after the model: smoothing (if set), then mirroring.
struct PoseFilterOptions {
  bool smooth = false;
  OneEuroOptions one_euro;
  bool mirror = false;  // mirror_unity_euler on every joint (a left-hand model drives a right hand)
};

}  // namespace handretarget
