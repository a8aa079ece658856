// Inference plans and the builder layers lower themselves into (as they lower themselves to ONNX
// through core/onnx_graph.h).
//
// An InferencePlan maps one sample to outputs using caller-owned scratch memory (a Workspace),
// so the hot path allocates nothing and any number of threads can share one plan, each with its
// own Workspace. A plan is immutable once built.
//
// PlanBuilder: a module's lower_plan(b, x) takes the PlanValue of its input (a [rows, cols]
// block of one sample's activations, e.g. [context, d_model]) and returns its output's, adding
// steps as it goes. The steps are the plan's fast kernels, so lowering code chooses them
// explicitly:
//   - dense: y = act(x W^T + b [+ residual]) as one packed matrix-vector product per row
//     (the activation and the residual are applied before the store);
//   - affine: a per-column x * s + t (eval BatchNorm) kept pending on the value and folded into
//     the weights of the next dense that reads it (W diag(s), W t + b); any other reader gets it
//     computed;
//   - layer_norm, add_rows (in place: the input value is consumed), attention, concat_cols.
// Buffers are sized at build time (the sample's shape is fixed) and live in the Workspace; the
// weights of every dense step sit in one buffer in the order run() reads them. A value that an
// in-place step has overwritten must not be used again: the builder throws std::logic_error
// (a bug in lowering code, not a user error).
//
// Step kinds defined above core (a target encoding's decode, the scaler's inverse, ...) join a
// plan as PlanKernels (kernel()). The finished step list is data (PlanProgram,
// core/plan_program.h): finish_program() returns it, make_plan() runs it, and it is written to
// and read from the model file's plan section (docs/model-format.md).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/tensor.h"

namespace handretarget {

// Scratch buffers for one thread of inference. Created by the plan, reused across calls.
class Workspace {
 public:
  virtual ~Workspace() = default;
};

class InferencePlan {
 public:
  virtual ~InferencePlan() = default;
  virtual Index input_size() const = 0;   // 4 * context
  virtual Index output_size() const = 0;
  virtual std::unique_ptr<Workspace> make_workspace() const = 0;
  // x: input_size() floats, y: output_size() floats. No allocation, no locks.
  virtual void run(const float* x, float* y, Workspace& ws) const = 0;
};

// The activation a dense step applies before its store: LeakyReLU(slope) (x > 0 ? x : slope x)
// or exact GELU 0.5 x (1 + erf(x / sqrt 2)) with Eigen's float erf, as core/ops/activation.
enum class PlanAct { none, leaky_relu, gelu };

class PlanBuilder;
struct PlanProgram;

// A named float block of a serialised step (a tensor of the model file).
struct PlanBlob {
  std::string field;  // e.g. "weight"
  Matrix value;
};

// A step kind defined above core: maps input_floats() contiguous floats to output_floats()
// floats. run() must not allocate, lock or keep state (plans are shared between threads).
class PlanKernel {
 public:
  virtual ~PlanKernel() = default;
  // The step's "kind" in the serialised plan; core's own kinds are reserved.
  virtual std::string kind() const = 0;
  virtual Index input_floats() const = 0;
  virtual Index output_floats() const = 0;
  virtual void run(const float* x, float* y) const = 0;
  // The step's own fields in the serialised plan (a JSON object merged into the step's; keys
  // "kind", "x", "y" are taken) and its float blobs.
  virtual nlohmann::json fields() const = 0;
  virtual std::vector<PlanBlob> blobs() const { return {}; }
};

// A [rows, cols] block of a plan buffer (row stride stride()). Cheap to copy; meaningful only
// with the builder that made it.
class PlanValue {
 public:
  PlanValue() = default;
  bool defined() const { return buffer_ >= 0; }
  Index rows() const { return rows_; }
  Index cols() const { return cols_; }
  Index stride() const { return stride_; }
  // The last n rows (a view: no step).
  PlanValue last_rows(Index n) const;
  // The same contiguous floats as [rows, cols] (a view; ShapeError unless contiguous and
  // rows * cols is the same count).
  PlanValue reshape(Index rows, Index cols) const;

 private:
  friend class PlanBuilder;
  int buffer_ = -1;
  Index offset_ = 0, rows_ = 0, cols_ = 0, stride_ = 0;
  int version_ = 0;  // the buffer's version when this value was made (in-place steps bump it)
  int affine_ = -1;  // pending per-column affine (index into the builder's list), or none
};

struct PlanDense {
  PlanAct act = PlanAct::none;
  float slope = 0.0f;   // LeakyReLU's negative slope
  PlanValue residual = {};  // added before the activation; [x.rows(), out] (undefined: none)
};

class PlanBuilder {
 public:
  // A plan whose input is input_floats floats, seen as a [1, input_floats] value.
  explicit PlanBuilder(Index input_floats);
  ~PlanBuilder();
  PlanBuilder(const PlanBuilder&) = delete;
  PlanBuilder& operator=(const PlanBuilder&) = delete;

  PlanValue input() const;
  // x:[n, in], w:[out, in], bias:[1, out] (or empty: none) -> [n, out]. The weights are copied.
  PlanValue dense(const PlanValue& x, const Matrix& w, const Matrix& bias,
                  const PlanDense& options = {});
  // x:[n, c] -> x * s + t per column (s, t: c floats), pending until a step reads it.
  PlanValue affine(const PlanValue& x, Eigen::VectorXf s, Eigen::VectorXf t);
  // x:[n, c] -> LayerNorm over each row (biased variance), gamma/beta [1, c]. In place.
  PlanValue layer_norm(const PlanValue& x, const Matrix& gamma, const Matrix& beta, float eps);
  // x:[n, c] + table [n, c]. In place.
  PlanValue add_rows(const PlanValue& x, const Matrix& table);
  // Multi-head attention of each row of q [n, D] over the rows of k and v [m, D]: per head h
  // (columns h*D/heads ..), softmax(q_h k_h^T / sqrt(D/heads)) v_h. -> [n, D]
  PlanValue attention(const PlanValue& q, const PlanValue& k, const PlanValue& v, Index heads);
  // [n, c_i] values side by side -> [n, sum c_i].
  PlanValue concat_cols(const std::vector<PlanValue>& parts);
  // x's rows * cols floats (contiguous after any pending affine) -> [1, k->output_floats()].
  // ShapeError unless x holds k->input_floats() floats.
  PlanValue kernel(const PlanValue& x, std::shared_ptr<const PlanKernel> k);

  // The plan computing y: its rows * cols floats, row after row, are the plan's output. The
  // builder is spent afterwards.
  std::unique_ptr<InferencePlan> finish(const PlanValue& y);
  // The same plan as data (make_plan(finish_program(y)) is finish(y)).
  PlanProgram finish_program(const PlanValue& y);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace handretarget
