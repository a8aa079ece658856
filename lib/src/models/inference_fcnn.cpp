// The FCNN's inference plan: eval-mode BatchNorm folded into the next dense layer, Dropout gone,
// each layer a packed matrix-vector product with bias and LeakyReLU applied before the store
// (inference_matvec.h), two preallocated ping-pong buffers per workspace.
#include "inference_plans.h"

#include <algorithm>
#include <vector>

#include "inference_matvec.h"

namespace handretarget {

namespace {

using inference::PackedDense;

class FcnnPlan : public InferencePlan {
 public:
  explicit FcnnPlan(const Fcnn& m) : in_(m.input_size()), slope_(m.options().leaky_slope) {
    // Eval BatchNorm after block i's activation is a per-feature affine a*s + t, with
    // s = gamma / sqrt(var + eps) and t = beta - mean * s. The next layer sees it as
    // W (a*s + t) + b = (W diag(s)) a + (W t + b), so it folds into that layer's weights.
    Eigen::VectorXf s, t;  // pending affine from the previous block (empty: none)
    auto fold = [&](const Linear& lin) {
      Matrix w = lin.weight().value();
      Eigen::VectorXf b = lin.bias().defined() ? Eigen::VectorXf(lin.bias().value().transpose())
                                               : Eigen::VectorXf::Zero(w.rows());
      if (s.size() != 0) {
        b.noalias() += w * t;
        w = w * s.asDiagonal();
        s.resize(0);
        t.resize(0);
      }
      return PackedDense(w, b.data());
    };
    for (const Fcnn::Block& b : m.blocks()) {
      layers_.push_back(fold(*b.linear));
      if (b.norm) {
        const BatchNorm1d& bn = *b.norm;
        const Eigen::ArrayXf rstd =
            (bn.running_var().row(0).transpose().array() + bn.options().eps).rsqrt();
        s = (bn.weight().value().row(0).transpose().array() * rstd).matrix();
        t = (bn.bias().value().row(0).transpose().array() -
             bn.running_mean().row(0).transpose().array() * s.array())
                .matrix();
      }
      width_ = std::max(width_, layers_.back().out);
    }
    layers_.push_back(fold(m.output_layer()));
    out_ = layers_.back().out;
    width_ = std::max(width_, out_);
    std::vector<PackedDense*> order;
    for (PackedDense& l : layers_) order.push_back(&l);
    arena_.pack(order);
  }

  Index input_size() const override { return in_; }
  Index output_size() const override { return out_; }

  struct Buffers : Workspace {
    explicit Buffers(Index n) : a(n), b(n) {}
    Eigen::VectorXf a, b;
  };
  std::unique_ptr<Workspace> make_workspace() const override {
    return std::make_unique<Buffers>(width_);
  }

  void run(const float* x, float* y, Workspace& ws) const override {
    auto& buf = static_cast<Buffers&>(ws);
    const float* cur = x;
    float* next = buf.a.data();
    float* spare = buf.b.data();
    const std::size_t hidden = layers_.size() - 1;
    for (std::size_t i = 0; i < hidden; ++i) {
      inference::dense(layers_[i], cur, next, nullptr, inference::Act::leaky_relu, slope_);
      cur = next;
      std::swap(next, spare);
    }
    inference::dense(layers_.back(), cur, y);
  }

 private:
  Index in_ = 0, out_ = 0, width_ = 0;
  float slope_ = 0.01f;
  std::vector<PackedDense> layers_;  // weights in arena_
  inference::PackedArena arena_;
};

}  // namespace

std::unique_ptr<InferencePlan> make_fcnn_plan(const Fcnn& model) {
  return std::make_unique<FcnnPlan>(model);
}

}  // namespace handretarget
