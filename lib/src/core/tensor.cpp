#include "handretarget/core/tensor.h"

#include <atomic>


#include "handretarget/core/errors.h"

namespace handretarget {

namespace {
thread_local bool t_grad_enabled = true;
}  // namespace

bool grad_enabled() { return t_grad_enabled; }
NoGradGuard::NoGradGuard() : previous_(t_grad_enabled) { t_grad_enabled = false; }
NoGradGuard::~NoGradGuard() { t_grad_enabled = previous_; }

void throw_shape_error(const char* op, const char* name_a, Shape a, const char* name_b, Shape b,
                       const char* rule) {
  throw ShapeError(std::string(op) + ": " + name_a + " is " + a.str() + ", " + name_b + " is " +
                   b.str() + "; " + rule);
}

Tensor::Tensor(Matrix value, bool requires_grad) : node_(std::make_shared<detail::Node>()) {
  node_->value = std::move(value);
  node_->requires_grad = requires_grad;
}

Tensor Tensor::zeros(Index rows, Index cols, bool requires_grad) {
  return Tensor(Matrix::Zero(rows, cols), requires_grad);
}

Tensor Tensor::constant(Index rows, Index cols, float v, bool requires_grad) {
  return Tensor(Matrix::Constant(rows, cols, v), requires_grad);
}

float Tensor::item() const {
  if (rows() != 1 || cols() != 1) {
    throw ShapeError("item: tensor is " + shape().str() + "; item() needs [1,1]");
  }
  return node_->value(0, 0);
}

const Matrix& Tensor::grad() const {
  detail::Node& n = *node_;
  if (n.grad.size() == 0) {
    n.grad = Matrix::Zero(n.value.rows(), n.value.cols());
  } else if (n.grad_stale) {
    n.grad.setZero();
  }
  n.grad_stale = false;
  return n.grad;
}

Matrix* Tensor::grad_for_write(bool* overwrite) const {
  detail::Node& n = *node_;
  if (!n.requires_grad) return nullptr;
  Matrix* grad = &n.grad;
  bool* stale = &n.grad_stale;
  if (!n.backward) detail::redirect_leaf_grad(node_, &grad, &stale);
  *overwrite = *stale || grad->size() == 0;
  if (grad->rows() != n.value.rows() || grad->cols() != n.value.cols()) {
    grad->resize(n.value.rows(), n.value.cols());
  }
  *stale = false;
  return grad;
}

void Tensor::zero_grad() const {
  if (node_->grad.size() != 0) node_->grad_stale = true;
}

Tensor Tensor::detach() const { return Tensor(node_->value, false); }

Tensor Tensor::make_result(const char* op, Matrix value, Inputs inputs, BackwardFn backward) {
  auto n = std::make_shared<detail::Node>();
  n->value = std::move(value);
  n->op = op;
  if (t_grad_enabled) {
    bool any = false;
    for (const Tensor& t : inputs) any = any || (t.defined() && t.requires_grad());
    if (any) {
      n->requires_grad = true;
      n->inputs = std::move(inputs);
      n->backward = std::move(backward);
    }
  }
  return Tensor(std::move(n));
}

Tensor Tensor::make_result(const char* op, Matrix value, Inputs inputs,
                           BackwardWithOutputFn backward) {
  Tensor t = make_result(op, std::move(value), std::move(inputs), BackwardFn());
  detail::Node* n = t.node_.get();
  if (n->requires_grad) {
    // A raw pointer to the node itself: the closure lives inside the node, so no cycle.
    n->backward = [n, fn = std::move(backward)](Inputs& in, const Matrix& g) { fn(in, n->value, g); };
  }
  return t;
}

void Tensor::backward() const {
  if (rows() != 1 || cols() != 1) {
    throw ShapeError("backward: tensor is " + shape().str() +
                     "; a non-scalar output needs an explicit seed gradient");
  }
  backward(Matrix::Ones(1, 1));
}

void Tensor::backward(const Matrix& seed) const {
  if (seed.rows() != rows() || seed.cols() != cols()) {
    throw_shape_error("backward", "output", shape(), "seed", {seed.rows(), seed.cols()},
                      "shapes must match");
  }
  if (!requires_grad()) return;
  // Iterative post-order DFS: deep graphs (long training chains) must not overflow the stack.
  // Nodes are marked with a fresh visit number instead of being kept in a hash set.
  static std::atomic<unsigned> visits{0};
  const unsigned mark = visits.fetch_add(1, std::memory_order_relaxed) + 1;
  std::vector<detail::Node*> order;
  std::vector<std::pair<detail::Node*, std::size_t>> stack;
  stack.emplace_back(node_.get(), 0);
  node_->visit = mark;
  while (!stack.empty()) {
    auto& [n, next] = stack.back();
    if (next < n->inputs.size()) {
      detail::Node* child = n->inputs[next++].node_.get();
      if (child != nullptr && child->backward && child->visit != mark) {
        child->visit = mark;
        stack.emplace_back(child, 0);
      }
    } else {
      order.push_back(n);
      stack.pop_back();
    }
  }
  accumulate_grad(seed);
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    detail::Node* n = *it;
    if (n->grad.size() != 0 && n->backward) n->backward(n->inputs, n->grad);
  }
  // Release the graph: interior results keep their values but drop inputs and closures.
  for (detail::Node* n : order) {
    n->inputs.clear();
    n->backward = nullptr;
  }
}

}  // namespace handretarget
