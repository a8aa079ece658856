#include "handretarget/data/rotation_encoding.h"

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/geometry.h"
#include "handretarget/core/shape.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/quote.h"
#include "handretarget/data/plan_steps.h"
#include "handretarget/data/rotation.h"

namespace handretarget {

namespace {

constexpr int kMaxPerJoint = 6;

Eigen::Matrix3d gram_schmidt(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2);

Eigen::Matrix3d rot6d_to_matrix(const double* in) {
  return gram_schmidt(Eigen::Vector3d(in[0], in[1], in[2]), Eigen::Vector3d(in[3], in[4], in[5]));
}
Eigen::Matrix3d quat_components_to_matrix(const double* in) {
  return quat_to_matrix(Quat{in[0], in[1], in[2], in[3]});  // normalises; ~0 -> identity
}

// decode_row of either encoding as a plan step (data/plan_steps.h).
class JointRotationKernel final : public PlanKernel {
 public:
  JointRotationKernel(std::string kind, int joints) : kind_(std::move(kind)), joints_(joints) {
    k_ = kind_ == "rot6d_to_euler" ? 6 : 4;
    decode_ = kind_ == "rot6d_to_euler" ? rot6d_to_matrix : quat_components_to_matrix;
  }
  std::string kind() const override { return kind_; }
  Index input_floats() const override { return Index{k_} * joints_; }
  Index output_floats() const override { return Index{kAnglesPerJoint} * joints_; }
  void run(const float* enc, float* angles_out) const override {
    // As JointRotationEncoding::decode_row.
    std::array<double, kMaxPerJoint> buf{};
    for (int j = 0; j < joints_; ++j) {
      for (int c = 0; c < k_; ++c) buf[c] = enc[k_ * j + c];
      const Eigen::Vector3d e = matrix_to_unity_euler(decode_(buf.data()));
      for (int a = 0; a < kAnglesPerJoint; ++a) {
        const float v = static_cast<float>(e[a]);
        angles_out[kAnglesPerJoint * j + a] = v <= -180.0f ? 180.0f : v;
      }
    }
  }
  nlohmann::json fields() const override { return {{"joints", joints_}}; }

 private:
  std::string kind_;
  int joints_ = 0, k_ = 0;
  Eigen::Matrix3d (*decode_)(const double*) = nullptr;
};

// Shared by both encodings: a fixed number of columns per joint, joint-major, so the columns
// of a finger (3 joints) are contiguous as TargetEncoding requires.
class JointRotationEncoding : public TargetEncoding {
 public:
  explicit JointRotationEncoding(const HandLayout& layout) : layout_(layout) {}

  const HandLayout& layout() const override { return layout_; }
  int n_encoded() const override { return per_joint() * layout_.n_joints(); }

  std::vector<int> finger_sizes() const override {
    return std::vector<int>(layout_.n_fingers(), per_joint() * kJointsPerFinger);
  }

  std::vector<std::string> column_names() const override {
    std::vector<std::string> names;
    names.reserve(n_encoded());
    for (int j = 0; j < layout_.n_joints(); ++j) {
      const std::string joint = layout_.joint_name(j);
      for (const char* c : component_names()) names.push_back(joint + "." + c);
    }
    return names;
  }

  Eigen::MatrixXd encode(const Eigen::MatrixXd& angles_deg) const override {
    if (angles_deg.cols() != layout_.n_angles()) {
      const std::string op = name() + ".encode";
      throw_shape_error(op.c_str(), "angles", {angles_deg.rows(), angles_deg.cols()}, "layout",
                        {1, layout_.n_angles()}, "angles must have one column per layout angle");
    }
    const int k = per_joint();
    Eigen::MatrixXd out(angles_deg.rows(), n_encoded());
    std::array<double, kMaxPerJoint> buf{};
    for (Index i = 0; i < angles_deg.rows(); ++i) {
      for (int j = 0; j < layout_.n_joints(); ++j) {
        encode_joint(joint_triple(angles_deg, i, j), j, buf.data());
        for (int c = 0; c < k; ++c) out(i, k * j + c) = buf[c];
      }
    }
    return out;
  }

  Eigen::MatrixXd decode(const Eigen::MatrixXd& encoded) const override {
    if (encoded.cols() != n_encoded()) {
      const std::string op = name() + ".decode";
      throw_shape_error(op.c_str(), "encoded", {encoded.rows(), encoded.cols()}, "encoding",
                        {1, n_encoded()}, "encoded must have n_encoded() columns");
    }
    const int k = per_joint();
    Eigen::MatrixXd out(encoded.rows(), layout_.n_angles());
    std::array<double, kMaxPerJoint> buf{};
    for (Index i = 0; i < encoded.rows(); ++i) {
      for (int j = 0; j < layout_.n_joints(); ++j) {
        for (int c = 0; c < k; ++c) buf[c] = encoded(i, k * j + c);
        const Eigen::Vector3d e = matrix_to_unity_euler(decode_joint(buf.data()));
        for (int a = 0; a < kAnglesPerJoint; ++a) out(i, kAnglesPerJoint * j + a) = e[a];
      }
    }
    return out;
  }

  void decode_row(const float* enc, float* angles_out) const override {
    const int k = per_joint();
    std::array<double, kMaxPerJoint> buf{};
    for (int j = 0; j < layout_.n_joints(); ++j) {
      for (int c = 0; c < k; ++c) buf[c] = enc[k * j + c];
      const Eigen::Vector3d e = matrix_to_unity_euler(decode_joint(buf.data()));
      for (int a = 0; a < kAnglesPerJoint; ++a) {
        // A value just above -180 can round to -180.0f, which is outside (-180, 180].
        const float v = static_cast<float>(e[a]);
        angles_out[kAnglesPerJoint * j + a] = v <= -180.0f ? 180.0f : v;
      }
    }
  }

  PlanValue lower_decode_plan(PlanBuilder& b, const PlanValue& encoded) const override {
    return b.kernel(encoded, make_joint_rotation_kernel(name() + "_to_euler", layout_.n_joints()));
  }

  // encoded [N, J k] -> [N, J, k] -> k component values [N, J] -> the joint's rotation matrix ->
  // canonical Euler triples, stacked back to [N, 3 J] in layout order (x, y, z per joint).
  OnnxValue lower_decode_onnx(const OnnxValue& encoded) const override {
    OnnxGraph::Scope scope(encoded.graph(), "decode_" + name());
    const std::int64_t joints = layout_.n_joints(), k = per_joint();
    const OnnxValue per_joint_values = encoded.reshape({0, joints, k});
    std::vector<OnnxValue> c;
    for (std::int64_t i = 0; i < k; ++i) c.push_back(per_joint_values.take(2, i));
    const OnnxEuler e = lower_matrix_to_unity_euler_onnx(lower_decode_joint_onnx(c));
    std::vector<OnnxValue> axes;
    for (const OnnxValue* a : {&e.x, &e.y, &e.z}) axes.push_back(a->reshape({0, joints, 1}));
    return onnx_concat(axes, 2).reshape({0, 3 * joints});
  }

 protected:
  virtual int per_joint() const = 0;
  virtual std::vector<const char*> component_names() const = 0;
  // Writes per_joint() numbers for joint j's Euler triple.
  virtual void encode_joint(const Eigen::Vector3d& e_deg, int j, double* out) const = 0;
  // per_joint() numbers -> a rotation matrix.
  virtual Eigen::Matrix3d decode_joint(const double* in) const = 0;
  // The same as ONNX nodes: per_joint() values [N, J] -> R.
  virtual OnnxRotation lower_decode_joint_onnx(const std::vector<OnnxValue>& c) const = 0;

  HandLayout layout_;
};

// ------------------------------------------------------------------------------------- rot6d

Eigen::Matrix3d gram_schmidt(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2) {
  const double n1 = a1.norm();
  const Eigen::Vector3d b1 = n1 < 1e-12 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(a1 / n1);
  Eigen::Vector3d u = a2 - b1.dot(a2) * b1;
  double nu = u.norm();
  if (nu <= 1e-12 * a2.norm()) {
    // a2 is (nearly) parallel to b1 or zero: any unit vector orthogonal to b1 gives a rotation;
    // the axis least aligned with b1 is the best-conditioned choice.
    Eigen::Index axis = 0;
    b1.cwiseAbs().minCoeff(&axis);
    u = Eigen::Vector3d::Unit(axis) - b1[axis] * b1;
    nu = u.norm();
  }
  const Eigen::Vector3d b2 = u / nu;
  Eigen::Matrix3d r;
  r.col(0) = b1;
  r.col(1) = b2;
  r.col(2) = b1.cross(b2);
  return r;
}

// gram_schmidt in float nodes, with the same fallbacks: |a1| < 1e-12 -> e_x; a2 (nearly) parallel
// to b1 -> u from the axis least aligned with b1 (the first smallest |b1_i|, as Eigen's minCoeff).
// "Nearly parallel" is |u| <= 1e-5 |a2| here, not 1e-12: in float, u = a2 - (b1.a2) b1 of an exactly
// parallel a2 is rounding noise of up to ~4e-7 |a2|, whose direction means nothing. Inputs between
// the two thresholds (a2 within ~1e-5 rad of a1's direction) decode differently from decode_row.
OnnxRotation lower_gram_schmidt_onnx(const std::vector<OnnxValue>& a1, const std::vector<OnnxValue>& a2) {
  OnnxGraph& g = a1[0].graph();
  OnnxGraph::Scope scope(g, "gram_schmidt");
  const OnnxValue n1 = (a1[0] * a1[0] + a1[1] * a1[1] + a1[2] * a1[2]).sqrt();
  const OnnxValue small1 = n1 < 1e-12f;
  const OnnxValue inv1 = 1.0f / n1.max(1e-30f);
  const OnnxValue b1[3] = {small1.select(1.0f, a1[0] * inv1), small1.select(0.0f, a1[1] * inv1),
                           small1.select(0.0f, a1[2] * inv1)};
  const OnnxValue d = b1[0] * a2[0] + b1[1] * a2[1] + b1[2] * a2[2];
  OnnxValue u[3] = {a2[0] - d * b1[0], a2[1] - d * b1[1], a2[2] - d * b1[2]};
  const OnnxValue nu = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
  const OnnxValue na2 = (a2[0] * a2[0] + a2[1] * a2[1] + a2[2] * a2[2]).sqrt();
  const OnnxValue parallel = !(nu > na2 * 1e-5f);
  const OnnxValue m[3] = {b1[0].abs(), b1[1].abs(), b1[2].abs()};
  const OnnxValue is_x = !(m[0] > m[1]) && !(m[0] > m[2]);
  const OnnxValue is_y = !is_x && !(m[1] > m[2]);
  const OnnxValue is_z = !is_x && !is_y;
  const OnnxValue e[3] = {is_x.to_float(), is_y.to_float(), is_z.to_float()};
  const OnnxValue bk = b1[0] * e[0] + b1[1] * e[1] + b1[2] * e[2];
  for (int i = 0; i < 3; ++i) u[i] = parallel.select(e[i] - bk * b1[i], u[i]);
  const OnnxValue inv_u = 1.0f / (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
  const OnnxValue b2[3] = {u[0] * inv_u, u[1] * inv_u, u[2] * inv_u};
  OnnxRotation r;
  for (int i = 0; i < 3; ++i) {
    r.m[i][0] = b1[i];
    r.m[i][1] = b2[i];
  }
  // b3 = b1 x b2
  r.m[0][2] = b1[1] * b2[2] - b1[2] * b2[1];
  r.m[1][2] = b1[2] * b2[0] - b1[0] * b2[2];
  r.m[2][2] = b1[0] * b2[1] - b1[1] * b2[0];
  return r;
}

class Rot6dEncoding final : public JointRotationEncoding {
 public:
  using JointRotationEncoding::JointRotationEncoding;
  std::string name() const override { return "rot6d"; }
  GeodesicLoss geodesic_loss() const override { return &geodesic_loss_rot6d; }
  nlohmann::json to_json() const override { return {{"name", "rot6d"}}; }

 protected:
  int per_joint() const override { return 6; }
  std::vector<const char*> component_names() const override {
    return {"R00", "R10", "R20", "R01", "R11", "R21"};
  }
  void encode_joint(const Eigen::Vector3d& e_deg, int, double* out) const override {
    const Eigen::Matrix3d r = unity_euler_to_matrix(e_deg);
    for (int c = 0; c < 3; ++c) {
      out[c] = r(c, 0);
      out[3 + c] = r(c, 1);
    }
  }
  Eigen::Matrix3d decode_joint(const double* in) const override { return rot6d_to_matrix(in); }
  OnnxRotation lower_decode_joint_onnx(const std::vector<OnnxValue>& c) const override {
    return lower_gram_schmidt_onnx({c[0], c[1], c[2]}, {c[3], c[4], c[5]});
  }
};

// -------------------------------------------------------------------------------------- quat

// The sign with the first component of magnitude > 1e-12 positive: a deterministic choice between
// q and -q when nothing else decides.
Quat first_component_positive(const Quat& q) {
  for (double c : {q.w, q.x, q.y, q.z}) {
    if (std::abs(c) > 1e-12) return c > 0.0 ? q : -q;
  }
  return q;
}

// A rotation (numerically) 180 deg from ref sits on the hemisphere boundary, where rounding would
// pick the sign; the tie band sends q and -q of it to the same representative.
Quat to_hemisphere(const Quat& q, const Quat& ref) {
  const double d = q.dot(ref);
  if (std::abs(d) <= 1e-12 * q.norm() * ref.norm()) return first_component_positive(q);
  return d > 0.0 ? q : -q;
}

class QuatEncoding final : public JointRotationEncoding {
 public:
  QuatEncoding(const HandLayout& layout, std::vector<Quat> reference)
      : JointRotationEncoding(layout), reference_(std::move(reference)) {}

  std::string name() const override { return "quat"; }
  GeodesicLoss geodesic_loss() const override { return &geodesic_loss_quat; }

  void fit(const Eigen::MatrixXd& angles_deg) override {
    if (angles_deg.cols() != layout_.n_angles() || angles_deg.rows() == 0) {
      throw_shape_error("quat.fit", "angles", {angles_deg.rows(), angles_deg.cols()}, "layout",
                        {1, layout_.n_angles()},
                        "angles needs at least one row and one column per layout angle");
    }
    for (int j = 0; j < layout_.n_joints(); ++j) {
      // Markley et al. 2007: the average rotation maximising sum (q_i . r)^2 is the principal
      // eigenvector of M = sum q_i q_i^T; it ignores the signs of the q_i, which is the point.
      Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
      for (Index i = 0; i < angles_deg.rows(); ++i) {
        const Quat q = unity_euler_to_quat(joint_triple(angles_deg, i, j));
        const Eigen::Vector4d v(q.w, q.x, q.y, q.z);
        m.noalias() += v * v.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(m);
      const Eigen::Vector4d r = es.eigenvectors().col(3);  // eigenvalues ascend
      reference_[j] = first_component_positive(Quat{r[0], r[1], r[2], r[3]});
    }
  }

  nlohmann::json to_json() const override {
    nlohmann::json refs = nlohmann::json::array();
    for (const Quat& q : reference_) refs.push_back({q.w, q.x, q.y, q.z});
    return {{"name", "quat"}, {"reference", refs}};
  }

 protected:
  int per_joint() const override { return 4; }
  std::vector<const char*> component_names() const override { return {"qw", "qx", "qy", "qz"}; }
  void encode_joint(const Eigen::Vector3d& e_deg, int j, double* out) const override {
    const Quat q = to_hemisphere(unity_euler_to_quat(e_deg), reference_[j]);
    out[0] = q.w;
    out[1] = q.x;
    out[2] = q.y;
    out[3] = q.z;
  }
  Eigen::Matrix3d decode_joint(const double* in) const override { return quat_components_to_matrix(in); }
  OnnxRotation lower_decode_joint_onnx(const std::vector<OnnxValue>& c) const override {
    return lower_quat_to_matrix_onnx({c[0], c[1], c[2], c[3]});
  }

 private:
  std::vector<Quat> reference_;
};

std::vector<Quat> parse_reference(const HandLayout& layout, const nlohmann::json& spec) {
  std::vector<Quat> refs(layout.n_joints());  // identity until fitted
  if (!spec.contains("reference")) return refs;
  const nlohmann::json& r = spec.at("reference");
  if (!r.is_array() || static_cast<int>(r.size()) != layout.n_joints()) {
    throw ConfigError("encoding quat: key 'reference' must be an array of " +
                      std::to_string(layout.n_joints()) +
                      " quaternions [w,x,y,z] (one per joint of layout " + layout.letters() +
                      "), got " + json_excerpt(r));
  }
  for (int j = 0; j < layout.n_joints(); ++j) {
    const nlohmann::json& q = r[j];
    bool ok = q.is_array() && q.size() == 4;
    for (std::size_t c = 0; ok && c < 4; ++c) ok = q[c].is_number();
    if (ok) {
      refs[j] = {q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>()};
      const double n = refs[j].norm();
      ok = std::isfinite(n) && n > 0.0;
    }
    if (!ok) {
      throw ConfigError("encoding quat: key 'reference[" + std::to_string(j) +
                        "]' must be 4 finite numbers [w,x,y,z], not all zero, got " + json_excerpt(q));
    }
  }
  return refs;
}

void check_keys(const nlohmann::json& spec, const std::string& name,
                std::initializer_list<const char*> allowed) {
  for (const auto& [key, value] : spec.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) throw ConfigError("encoding " + name + ": unknown key " + quote_excerpt(key));
  }
}

}  // namespace

std::unique_ptr<TargetEncoding> make_rotation_encoding(const HandLayout& layout,
                                                       const nlohmann::json& spec) {
  if (!spec.is_object() || !spec.contains("name") || !spec.at("name").is_string()) {
    throw ConfigError("encoding: key 'name' must be a string (\"rot6d\" or \"quat\"), spec is " +
                      json_excerpt(spec));
  }
  const std::string name = spec.at("name").get<std::string>();
  if (name == "rot6d") {
    check_keys(spec, name, {"name"});
    return std::make_unique<Rot6dEncoding>(layout);
  }
  if (name == "quat") {
    check_keys(spec, name, {"name", "reference"});
    return std::make_unique<QuatEncoding>(layout, parse_reference(layout, spec));
  }
  throw ConfigError("encoding: key 'name': unknown rotation encoding " + quote_excerpt(name) +
                    " (expected \"rot6d\" or \"quat\")");
}

std::shared_ptr<const PlanKernel> make_joint_rotation_kernel(const std::string& kind, int joints) {
  if (kind != "rot6d_to_euler" && kind != "quat_to_euler") {
    throw std::logic_error("make_joint_rotation_kernel: unknown kind " + kind);
  }
  return std::make_shared<JointRotationKernel>(kind, joints);
}

}  // namespace handretarget
