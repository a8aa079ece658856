#include "handretarget/serve/pose_filter.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "handretarget/core/errors.h"
#include "handretarget/core/quote.h"

namespace handretarget {

namespace {

std::string ranges_text() {
  char buf[200];
  std::snprintf(buf, sizeof buf, "MIN_CUTOFF in %g..%g Hz, BETA in 0..%g (Hz per rad/s), D_CUTOFF in %g..%g Hz",
                kMinCutoffLo, kMinCutoffHi, kBetaHi, kMinCutoffLo, kMinCutoffHi);
  return buf;
}

bool in(double v, double lo, double hi) { return v >= lo && v <= hi; }  // false for NaN

// The paper's smoothing factor for a cut-off fc (Hz) and a frame interval dt (s).
double smoothing_factor(double dt, double fc) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * fc);
  return 1.0 / (1.0 + tau / dt);
}

// Unit d -> its rotation vector (axis times angle, rad); d.w >= 0.
void log_unit(const Quat& d, double& rx, double& ry, double& rz) {
  const double s = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  // 2 atan2(s, w) / s tends to 2 / w as s -> 0; below 1e-12 the series' next term is < 1e-24.
  const double k = s > 1e-12 ? 2.0 * std::atan2(s, d.w) / s : 2.0 / d.w;
  rx = k * d.x;
  ry = k * d.y;
  rz = k * d.z;
}

// Rotation vector (rad) -> unit quaternion.
Quat exp_rotation(double rx, double ry, double rz) {
  const double angle = std::sqrt(rx * rx + ry * ry + rz * rz);
  const double half = 0.5 * angle;
  // sin(angle/2) / angle tends to 1/2 as angle -> 0.
  const double k = angle > 1e-12 ? std::sin(half) / angle : 0.5;
  return {std::cos(half), k * rx, k * ry, k * rz};
}

// Degrees in float, canonical: a double just above -180 can round to -180.0f, written as 180.
float canonical_float_deg(double d) {
  const float f = static_cast<float>(d);
  return f <= -180.0f ? f + 360.0f : f;
}

Quat normalized(const Quat& q) {
  const double n = q.norm();
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}

}  // namespace

void validate(const OneEuroOptions& o, const std::string& what) {
  if (!in(o.min_cutoff_hz, kMinCutoffLo, kMinCutoffHi) || !in(o.beta, 0.0, kBetaHi) ||
      !in(o.d_cutoff_hz, kMinCutoffLo, kMinCutoffHi)) {
    char buf[120];
    std::snprintf(buf, sizeof buf, "%s: MIN_CUTOFF %g, BETA %g, D_CUTOFF %g: ", what.c_str(), o.min_cutoff_hz, o.beta,
                  o.d_cutoff_hz);
    throw ConfigError(buf + ("out of range; expected " + ranges_text()));
  }
}

OneEuroOptions parse_one_euro(const std::string& text, const std::string& what) {
  double v[3] = {0.0, 0.0, OneEuroOptions{}.d_cutoff_hz};
  int n = 0;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  const auto bad = [&] {
    return ConfigError(what + ": " + quote_excerpt(text) + " is not MIN_CUTOFF,BETA[,D_CUTOFF] (numbers, e.g. 1,0.3); " +
                       ranges_text());
  };
  while (true) {
    if (n == 3) throw bad();
    const auto r = std::from_chars(p, end, v[n], std::chars_format::general);
    if (r.ec != std::errc() || r.ptr == p) throw bad();
    ++n;
    p = r.ptr;
    if (p == end) break;
    if (*p != ',') throw bad();
    ++p;
  }
  if (n < 2) throw bad();
  const OneEuroOptions o{v[0], v[1], v[2]};
  validate(o, what);
  return o;
}

OneEuroPoseFilter::OneEuroPoseFilter(int n_joints, const OneEuroOptions& options)
    : options_(options), joints_(static_cast<std::size_t>(n_joints > 0 ? n_joints : 0)) {
  validate(options, "OneEuroPoseFilter");
}

void OneEuroPoseFilter::reset() { started_ = false; }

void OneEuroPoseFilter::apply(float* angles, double time_s) {
  if (!started_) {
    for (std::size_t j = 0; j < joints_.size(); ++j) {
      const float* e = angles + 3 * j;
      joints_[j] = {unity_euler_to_quat({e[0], e[1], e[2]}), 0.0, 0.0, 0.0};
    }
    started_ = true;
    last_time_ = time_s;
    return;  // the first frame passes through: there is nothing to smooth it with
  }
  double dt = time_s - last_time_;
  // A step under kMinTimeStepS (data/csv.h; less a millionth of it for decimal stamps, as the
  // readers allow) counts as a repeat: rx / dt would overflow.
  if (dt >= kMinTimeStepS * (1.0 - 1e-6) && std::isfinite(dt)) {
    last_dt_ = dt;
  } else {
    dt = last_dt_;
  }
  last_time_ = std::isfinite(time_s) ? std::max(time_s, last_time_) : last_time_ + dt;
  const double a_d = smoothing_factor(dt, options_.d_cutoff_hz);
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    Joint& s = joints_[j];
    float* e = angles + 3 * j;
    Quat q = unity_euler_to_quat({e[0], e[1], e[2]});
    if (q.dot(s.q) < 0.0) q = -q;  // sign continuity: the nearer of q and -q
    double rx, ry, rz;
    log_unit(quat_mul(s.q.conjugate(), q), rx, ry, rz);
    s.wx += a_d * (rx / dt - s.wx);
    s.wy += a_d * (ry / dt - s.wy);
    s.wz += a_d * (rz / dt - s.wz);
    const double speed = std::sqrt(s.wx * s.wx + s.wy * s.wy + s.wz * s.wz);
    const double a = smoothing_factor(dt, options_.min_cutoff_hz + options_.beta * speed);
    // slerp(q_hat, q, a) = q_hat exp(a log(q_hat^-1 q)); renormalised against drift.
    s.q = normalized(quat_mul(s.q, exp_rotation(a * rx, a * ry, a * rz)));
    const Eigen::Vector3d out = quat_to_unity_euler(s.q);
    e[0] = static_cast<float>(out.x());
    e[1] = canonical_float_deg(out.y());
    e[2] = canonical_float_deg(out.z());
  }
}

}  // namespace handretarget
