// Float32 tensors with reverse-mode autograd.
//
// A Tensor is a cheap handle (shared ownership) to a node holding a row-major [rows, cols]
// Eigen matrix, an optional gradient of the same shape, and, for op results, the inputs and
// the backward function that the op wrote next to its forward formula. backward() walks the
// graph without recursion. While a NoGradGuard is alive on a thread, ops record nothing.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "handretarget/core/shape.h"

namespace handretarget {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowVector = Eigen::Matrix<float, 1, Eigen::Dynamic>;
using MatrixMap = Eigen::Map<Matrix>;
using ConstMatrixMap = Eigen::Map<const Matrix>;

class Tensor;
using Inputs = std::vector<Tensor>;
// Receives the op's inputs and the gradient of the loss w.r.t. the op's output; adds into the
// inputs' gradients with Tensor::accumulate_grad (which skips inputs that need none).
using BackwardFn = std::function<void(Inputs& inputs, const Matrix& grad_out)>;
// The same, also given the op's own output (for ops whose gradient is a function of it, such
// as activations fused into a product), so the op need not save a copy.
using BackwardWithOutputFn =
    std::function<void(Inputs& inputs, const Matrix& output, const Matrix& grad_out)>;

namespace detail {
struct Node {
  Matrix value;
  Matrix grad;  // empty (0x0) until something accumulates into it
  // zero_grad() marks the gradient stale instead of clearing it: the next accumulation then
  // overwrites the buffer in place, which saves a pass over every parameter per step.
  bool grad_stale = false;
  bool requires_grad = false;
  unsigned visit = 0;  // backward()'s traversal mark
  const char* op = "leaf";
  Inputs inputs;
  BackwardFn backward;
};

// On a worker shard of a data-parallel step (core/data_parallel.h), points *grad and *stale at
// the shard's own buffer for leaf n, so that shards never write a shared parameter's gradient;
// leaves them alone on every other thread.
void redirect_leaf_grad(const std::shared_ptr<Node>& n, Matrix** grad, bool** stale);
}  // namespace detail

class Tensor {
 public:
  Tensor() = default;  // a null handle; defined() is false
  explicit Tensor(Matrix value, bool requires_grad = false);

  static Tensor zeros(Index rows, Index cols, bool requires_grad = false);
  static Tensor constant(Index rows, Index cols, float v, bool requires_grad = false);

  bool defined() const { return node_ != nullptr; }
  Shape shape() const { return {node_->value.rows(), node_->value.cols()}; }
  Index rows() const { return node_->value.rows(); }
  Index cols() const { return node_->value.cols(); }
  const char* op() const { return node_->op; }

  const Matrix& value() const { return node_->value; }
  // In-place access for optimisers and loaders. Never change a value that a recorded graph
  // still needs for its backward pass.
  Matrix& mutable_value() const { return node_->value; }
  float item() const;  // the single value of a [1,1] tensor; ShapeError otherwise

  bool requires_grad() const { return node_->requires_grad; }
  void set_requires_grad(bool r) const { node_->requires_grad = r; }
  bool has_grad() const { return node_->grad.size() != 0; }
  // The gradient; a zero matrix of the value's shape if nothing was accumulated.
  const Matrix& grad() const;
  void zero_grad() const;

  // grad += g, allocating on first use; a no-op for tensors that need no gradient.
  template <typename Derived>
  void accumulate_grad(const Eigen::MatrixBase<Derived>& g) const {
    detail::Node& n = *node_;
    if (!n.requires_grad) return;
    Matrix* grad = &n.grad;
    bool* stale = &n.grad_stale;
    if (!n.backward) detail::redirect_leaf_grad(node_, &grad, &stale);
    if (grad->size() == 0) {
      *grad = g;
    } else if (*stale) {
      // g never refers to this node's own gradient (it comes from the op's output).
      grad->noalias() = g;
    } else {
      grad->noalias() += g;
    }
    *stale = false;
  }

  // For ops that write a gradient in parts (one block per thread): the gradient buffer, sized
  // to the value, and in *overwrite whether its old contents must be replaced (new or stale)
  // rather than added to. The caller then writes every entry. Null when no gradient is needed.
  Matrix* grad_for_write(bool* overwrite) const;

  // Reverse pass from this tensor. A [1,1] tensor is seeded with 1; otherwise pass the seed.
  // The graph is released afterwards (inputs and backward functions of interior nodes).
  void backward() const;
  void backward(const Matrix& seed) const;

  // A new leaf sharing nothing with the graph (the value is copied).
  Tensor detach() const;

  // Builds an op result: records inputs and backward only when grad mode is on and at least
  // one input requires a gradient.
  static Tensor make_result(const char* op, Matrix value, Inputs inputs, BackwardFn backward);
  static Tensor make_result(const char* op, Matrix value, Inputs inputs,
                            BackwardWithOutputFn backward);

  bool same_node(const Tensor& o) const { return node_ == o.node_; }

 private:
  explicit Tensor(std::shared_ptr<detail::Node> n) : node_(std::move(n)) {}
  std::shared_ptr<detail::Node> node_;
};

// Grad mode is per thread. While a guard lives, ops record no graph (inference, evaluation).
class NoGradGuard {
 public:
  NoGradGuard();
  ~NoGradGuard();
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  bool previous_;
};
bool grad_enabled();

}  // namespace handretarget
