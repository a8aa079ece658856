#include "handretarget/data/plan_steps.h"

#include <cmath>
#include <limits>
#include <utility>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/euler_encoding.h"

namespace handretarget {

namespace {

constexpr Index kMaxKernelFloats = Index{1} << 20;

[[noreturn]] void bad(const std::string& where, const std::string& what) { throw ParseError(where + ": " + what); }

const nlohmann::json& array_field(const PlanStepReader& s, const char* key, std::size_t min_size) {
  if (!s.step.contains(key) || !s.step.at(key).is_array()) bad(s.where, std::string("missing array '") + key + "'");
  const nlohmann::json& a = s.step.at(key);
  if (a.size() < min_size || a.size() > static_cast<std::size_t>(kMaxKernelFloats)) {
    bad(s.where + "." + key, std::to_string(a.size()) + " entries, expected " + std::to_string(min_size) + " to " +
                                 std::to_string(kMaxKernelFloats));
  }
  return a;
}

Index int_of(const PlanStepReader& s, const char* key, Index lo, Index hi) {
  if (!s.step.contains(key)) bad(s.where, std::string("missing field '") + key + "'");
  const nlohmann::json& v = s.step.at(key);
  if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi) {
    bad(s.where + "." + key, json_excerpt(v) + " is not an integer in [" + std::to_string(lo) + ", " +
                                 std::to_string(hi) + "]");
  }
  return static_cast<Index>(v.get<long long>());
}

Eigen::VectorXd doubles_of(const PlanStepReader& s, const char* key) {
  const nlohmann::json& a = array_field(s, key, 1);
  Eigen::VectorXd out(static_cast<Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::string at = s.where + "." + key + "[";
    at += std::to_string(i);
    at += ']';
    if (!a[i].is_number()) bad(at, "expected a number, got " + json_excerpt(a[i]));
    const double d = a[i].get<double>();
    // The scaler's own range check: a value beyond float32 makes every reply Inf.
    if (!std::isfinite(d) || std::fabs(d) > static_cast<double>(std::numeric_limits<float>::max())) {
      bad(at, json_excerpt(a[i]) + " is outside float32's range");
    }
    out(static_cast<Index>(i)) = d;
  }
  return out;
}

nlohmann::json doubles_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

class ScaleShiftF64 final : public PlanKernel {
 public:
  ScaleShiftF64(Eigen::VectorXd scale, Eigen::VectorXd shift) : scale_(std::move(scale)), shift_(std::move(shift)) {}
  std::string kind() const override { return "scale_shift_f64"; }
  Index input_floats() const override { return scale_.size(); }
  Index output_floats() const override { return scale_.size(); }
  void run(const float* x, float* y) const override {
    // As StandardScaler::inverse_transform_row.
    for (Index i = 0; i < scale_.size(); ++i) y[i] = static_cast<float>(static_cast<double>(x[i]) * scale_(i) + shift_(i));
  }
  nlohmann::json fields() const override { return {{"mul", doubles_json(scale_)}, {"add", doubles_json(shift_)}}; }

 private:
  Eigen::VectorXd scale_, shift_;
};

class CombineRows final : public PlanKernel {
 public:
  CombineRows(Matrix rows, Eigen::VectorXf shift) : rows_(std::move(rows)), shift_(std::move(shift)) {}
  std::string kind() const override { return "combine_rows"; }
  Index input_floats() const override { return rows_.rows(); }
  Index output_floats() const override { return rows_.cols(); }
  void run(const float* z, float* out) const override {
    // As Pca::inverse_transform_row.
    const Index k = rows_.rows(), d = rows_.cols();
    for (Index j = 0; j < d; ++j) out[j] = shift_(j);
    for (Index c = 0; c < k; ++c) {
      const float zc = z[c];
      const float* row = rows_.data() + c * d;
      for (Index j = 0; j < d; ++j) out[j] += zc * row[j];
    }
  }
  nlohmann::json fields() const override { return {{"k", rows_.rows()}, {"d", rows_.cols()}}; }
  std::vector<PlanBlob> blobs() const override { return {{"rows", rows_}, {"shift", Matrix(shift_.transpose())}}; }

 private:
  Matrix rows_;
  Eigen::VectorXf shift_;
};

class DegreesFromSinCos final : public PlanKernel {
 public:
  DegreesFromSinCos(std::vector<int> column, std::vector<int> mode, int n_encoded)
      : column_(std::move(column)), mode_(std::move(mode)), n_encoded_(n_encoded) {}
  std::string kind() const override { return "degrees_from_sincos"; }
  Index input_floats() const override { return n_encoded_; }
  Index output_floats() const override { return static_cast<Index>(column_.size()); }
  void run(const float* enc, float* angles_out) const override {
    // As SinCosEncoding::decode_row.
    for (std::size_t i = 0; i < column_.size(); ++i) {
      const int c = column_[i];
      const double d = mode_[i] != 0 ? atan2_degrees(enc[c], enc[c + 1]) : wrap_degrees(double{enc[c]});
      angles_out[i] = wrap_degrees(static_cast<float>(d));
    }
  }
  nlohmann::json fields() const override { return {{"n_encoded", n_encoded_}, {"column", column_}, {"sincos", mode_}}; }

 private:
  std::vector<int> column_, mode_;
  int n_encoded_;
};

class WrapDegrees final : public PlanKernel {
 public:
  explicit WrapDegrees(int n) : n_(n) {}
  std::string kind() const override { return "wrap_degrees"; }
  Index input_floats() const override { return n_; }
  Index output_floats() const override { return n_; }
  void run(const float* x, float* y) const override {
    for (int i = 0; i < n_; ++i) y[i] = wrap_degrees(x[i]);  // as RawEulerEncoding::decode_row
  }
  nlohmann::json fields() const override { return {{"n", n_}}; }

 private:
  int n_;
};

}  // namespace

std::shared_ptr<const PlanKernel> make_scale_shift_f64_kernel(Eigen::VectorXd scale, Eigen::VectorXd shift) {
  return std::make_shared<ScaleShiftF64>(std::move(scale), std::move(shift));
}
std::shared_ptr<const PlanKernel> make_combine_rows_kernel(Matrix rows, Eigen::VectorXf shift) {
  return std::make_shared<CombineRows>(std::move(rows), std::move(shift));
}
std::shared_ptr<const PlanKernel> make_degrees_from_sincos_kernel(std::vector<int> column, std::vector<int> mode,
                                                                   int n_encoded) {
  return std::make_shared<DegreesFromSinCos>(std::move(column), std::move(mode), n_encoded);
}
std::shared_ptr<const PlanKernel> make_wrap_degrees_kernel(int n) { return std::make_shared<WrapDegrees>(n); }

PlanValue lower_scaler_inverse_plan(PlanBuilder& b, const PlanValue& z, const StandardScaler& scaler) {
  return b.kernel(z, make_scale_shift_f64_kernel(scaler.scale().transpose(), scaler.mean().transpose()));
}

std::shared_ptr<const PlanKernel> read_data_plan_kernel(const std::string& kind, const PlanStepReader& s) {
  if (kind == "scale_shift_f64") {
    Eigen::VectorXd scale = doubles_of(s, "mul"), shift = doubles_of(s, "add");
    if (scale.size() != shift.size()) {
      bad(s.where, "'mul' has " + std::to_string(scale.size()) + " entries, 'add' " + std::to_string(shift.size()));
    }
    return make_scale_shift_f64_kernel(std::move(scale), std::move(shift));
  }
  if (kind == "combine_rows") {
    const Index k = int_of(s, "k", 1, kMaxKernelFloats), d = int_of(s, "d", 1, kMaxKernelFloats);
    const Matrix& rows = s.blob("rows", k, d);
    const Matrix& shift = s.blob("shift", 1, d);
    return make_combine_rows_kernel(rows, Eigen::VectorXf(shift.row(0).transpose()));
  }
  if (kind == "degrees_from_sincos") {
    const Index n_encoded = int_of(s, "n_encoded", 1, kMaxKernelFloats);
    const nlohmann::json& column = array_field(s, "column", 1);
    const nlohmann::json& mode = array_field(s, "sincos", 1);
    if (column.size() != mode.size()) {
      bad(s.where, "'column' has " + std::to_string(column.size()) + " entries, 'sincos' " + std::to_string(mode.size()));
    }
    std::vector<int> c(column.size()), m(mode.size());
    for (std::size_t i = 0; i < column.size(); ++i) {
      std::string at = "[";
      at += std::to_string(i);
      at += ']';
      if (!mode[i].is_number_integer() || (mode[i].get<long long>() != 0 && mode[i].get<long long>() != 1)) {
        bad(s.where + ".sincos" + at, json_excerpt(mode[i]) + " is not 0 (degrees) or 1 (sin, cos)");
      }
      m[i] = static_cast<int>(mode[i].get<long long>());
      // A sin, cos pair reads two columns.
      const long long last = n_encoded - 1 - m[i];
      if (!column[i].is_number_integer() || column[i].get<long long>() < 0 || column[i].get<long long>() > last) {
        bad(s.where + ".column" + at, json_excerpt(column[i]) + " is not a column in [0, " + std::to_string(last) +
                                          "] of the " + std::to_string(n_encoded) + " inputs");
      }
      c[i] = static_cast<int>(column[i].get<long long>());
    }
    return make_degrees_from_sincos_kernel(std::move(c), std::move(m), static_cast<int>(n_encoded));
  }
  if (kind == "wrap_degrees") return make_wrap_degrees_kernel(static_cast<int>(int_of(s, "n", 1, kMaxKernelFloats)));
  if (kind == "rot6d_to_euler" || kind == "quat_to_euler") {
    return make_joint_rotation_kernel(kind, static_cast<int>(int_of(s, "joints", 1, kMaxKernelFloats / 6)));
  }
  return nullptr;
}

}  // namespace handretarget
