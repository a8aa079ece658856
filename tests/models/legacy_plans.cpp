// The FCNN and Transformer inference plans as they were written by hand before the layers
// lowered themselves (lib/src/models/inference_fcnn.cpp and inference_transformer.cpp at
// fc38258), kept verbatim apart from names so that tests/models/plan_lowering_test.cpp can check
// that the lowered plans compute the same bits. Test-only; delete together with that test case
// once nobody needs the comparison.
#include "legacy_plans.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/inference_kernels.h"
#include "core/inference_matvec.h"

namespace handretarget::legacy {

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

using inference::Act;
using inference::dense;
using inference::dense_rows;
using Dense = inference::PackedDense;

Dense dense_of(const Matrix& w, const Matrix& b) {
  return Dense(w, b.size() ? b.data() : nullptr);  // b: [1, out]
}
Dense dense_of(const Linear& l) {
  return dense_of(l.weight().value(), l.bias().defined() ? l.bias().value() : Matrix());
}

struct Norm {
  Eigen::VectorXf gamma, beta;
  float eps = 1e-5f;
  Norm() = default;
  explicit Norm(const LayerNorm& n)
      : gamma(n.weight().value().row(0).transpose()),
        beta(n.bias().value().row(0).transpose()),
        eps(n.options().eps) {}
  void run_rows(float* x, Index rows) const {
    inference::layer_norm_rows(x, rows, gamma.size(), gamma, beta, eps);
  }
};

struct Layer {
  Dense q, k, v, o;  // T > 1
  Dense vo;          // T = 1: out_proj after V, folded
  Dense ff1, ff2;
  Norm norm1, norm2;
};

class TransformerPlan : public InferencePlan {
 public:
  explicit TransformerPlan(const HandTransformer& m)
      : frame_inputs_(m.io().frame_inputs),
        seq_(m.io().context),
        d_(m.options().d_model),
        heads_(m.options().heads),
        out_(m.output_size()),
        embed1_(dense_of(m.embed().get<Linear>(0))),
        embed2_(dense_of(m.embed().get<Linear>(1))),
        embed_norm_(m.embed().get<LayerNorm>(2)),
        positions_(m.positions()) {
    for (const auto& l : m.layers()) {
      Layer p;
      const MultiheadAttention& a = l->self_attn();
      const Matrix& wo = a.out_proj().weight().value();
      if (seq_ == 1) {
        const Matrix w = wo * a.wv().value();
        const Matrix b = a.bv().value() * wo.transpose() + a.out_proj().bias().value();
        p.vo = dense_of(w, b);
      } else {
        p.q = dense_of(a.wq().value(), a.bq().value());
        p.k = dense_of(a.wk().value(), a.bk().value());
        p.v = dense_of(a.wv().value(), a.bv().value());
        p.o = dense_of(a.out_proj());
      }
      p.ff1 = dense_of(l->linear1());
      p.ff2 = dense_of(l->linear2());
      p.norm1 = Norm(l->norm1());
      p.norm2 = Norm(l->norm2());
      ff_ = std::max(ff_, p.ff1.out);
      layers_.push_back(std::move(p));
    }
    // All heads' first layers read the same row: stack them into one [sum hidden, D] layer.
    Index hidden = 0;
    for (const auto& h : m.heads()) hidden += h->get<Linear>(0).weight().rows();
    Matrix w1(hidden, d_), b1(1, hidden);
    Index at = 0;
    for (const auto& h : m.heads()) {
      const Linear& fc1 = h->get<Linear>(0);
      const Index n = fc1.weight().rows();
      w1.middleRows(at, n) = fc1.weight().value();
      b1.middleCols(at, n) = fc1.bias().value();
      head_rows_.push_back(at);
      heads2_.push_back(dense_of(h->get<Linear>(1)));
      at += n;
    }
    heads1_ = dense_of(w1, b1);
    for (const Dense& h : heads2_) concat_ += h.out;
    if (m.synergy() != nullptr) synergy_ = dense_of(*m.synergy());
    // One weight stream in the order run() reads it.
    std::vector<Dense*> order = {&embed1_, &embed2_};
    for (Layer& l : layers_) {
      for (Dense* d : {&l.k, &l.v, &l.q, &l.o, &l.vo, &l.ff1, &l.ff2})
        if (d->out > 0) order.push_back(d);
    }
    order.push_back(&heads1_);
    for (Dense& h : heads2_) order.push_back(&h);
    if (synergy_.out > 0) order.push_back(&synergy_);
    arena_.pack(order);
  }

  Index input_size() const override { return frame_inputs_ * seq_; }
  Index output_size() const override { return out_; }

  struct Buffers : Workspace {
    Matrix x, h, q, k, v, att, ff, e;
    Eigen::VectorXf p, head_hidden, concat;
  };
  std::unique_ptr<Workspace> make_workspace() const override {
    auto b = std::make_unique<Buffers>();
    b->x.resize(seq_, d_);
    b->h.resize(seq_, d_);
    b->q.resize(seq_, d_);
    b->k.resize(seq_, d_);
    b->v.resize(seq_, d_);
    b->att.resize(seq_, d_);
    b->ff.resize(seq_, std::max<Index>(ff_, 1));
    b->e.resize(seq_, embed1_.out);
    b->p.resize(seq_);
    b->head_hidden.resize(heads1_.out);
    b->concat.resize(concat_);
    return b;
  }

  void run(const float* x, float* y, Workspace& ws) const override {
    auto& b = static_cast<Buffers&>(ws);
    const Index t_all = seq_;
    // Embedding, per frame, then positions.
    dense_rows(embed1_, x, t_all, embed1_.in, b.e.data(), embed1_.out, nullptr, 0, Act::gelu);
    dense_rows(embed2_, b.e.data(), t_all, embed2_.in, b.x.data(), d_);
    embed_norm_.run_rows(b.x.data(), t_all);
    b.x += positions_;
    Index rows = t_all;  // rows of b.x still needed
    for (std::size_t li = 0; li < layers_.size(); ++li) {
      const Layer& l = layers_[li];
      const bool last = li + 1 == layers_.size();
      // Output rows of this layer: all of them, or only the newest in the last layer.
      const Index first = last ? rows - 1 : 0;
      const Index n = rows - first;
      float* xr = b.x.data() + first * d_;
      // h = norm1(x + attn(x)) in b.att; x = norm2(h + ff2(gelu(ff1(h)))) in b.x rows 0..n-1.
      if (seq_ == 1) {
        dense(l.vo, xr, b.att.data(), xr);
      } else {
        attention(l, b, rows, first);
        dense_rows(l.o, b.h.data(), n, d_, b.att.data(), d_, xr, d_);
      }
      l.norm1.run_rows(b.att.data(), n);
      const Index ff = l.ff1.out;
      dense_rows(l.ff1, b.att.data(), n, d_, b.ff.data(), ff, nullptr, 0, Act::gelu);
      dense_rows(l.ff2, b.ff.data(), n, ff, b.x.data(), d_, b.att.data(), d_);
      l.norm2.run_rows(b.x.data(), n);
      rows = n;
    }
    // b.x row rows-1 is the newest frame's encoding.
    const float* top = b.x.data() + (rows - 1) * d_;
    dense(heads1_, top, b.head_hidden.data(), nullptr, Act::gelu);
    float* cat = synergy_.out > 0 ? b.concat.data() : y;
    Index at = 0;
    for (std::size_t f = 0; f < heads2_.size(); ++f) {
      dense(heads2_[f], b.head_hidden.data() + head_rows_[f], cat + at);
      at += heads2_[f].out;
    }
    if (synergy_.out > 0) dense(synergy_, cat, y);
  }

 private:
  // Multi-head attention of the rows first..rows-1 of b.x over keys 0..rows-1; writes the
  // per-head outputs (before out_proj) to b.h rows 0..rows-first-1.
  void attention(const Layer& l, Buffers& b, Index rows, Index first) const {
    const Index n = rows - first;
    dense_rows(l.k, b.x.data(), rows, d_, b.k.data(), d_);
    dense_rows(l.v, b.x.data(), rows, d_, b.v.data(), d_);
    dense_rows(l.q, b.x.data() + first * d_, n, d_, b.q.data(), d_);
    const Index dh = d_ / heads_;
    const float scale = 1.0f / std::sqrt(static_cast<float>(dh));
    for (Index i = 0; i < n; ++i) {
      for (Index hd = 0; hd < heads_; ++hd) {
        const auto qi = b.q.row(i).segment(hd * dh, dh);
        auto p = b.p.head(rows);
        for (Index j = 0; j < rows; ++j) p(j) = qi.dot(b.k.row(j).segment(hd * dh, dh)) * scale;
        p.array() = (p.array() - p.maxCoeff()).exp();
        p /= p.sum();
        auto o = b.h.row(i).segment(hd * dh, dh);
        o.setZero();
        for (Index j = 0; j < rows; ++j) o += p(j) * b.v.row(j).segment(hd * dh, dh);
      }
    }
  }

  Index frame_inputs_, seq_, d_, heads_, out_;
  Index ff_ = 0, concat_ = 0;
  Dense embed1_, embed2_;
  Norm embed_norm_;
  Matrix positions_;
  std::vector<Layer> layers_;
  Dense heads1_;
  std::vector<Index> head_rows_;
  std::vector<Dense> heads2_;
  Dense synergy_;  // out == 0: none
  inference::PackedArena arena_;  // every layer's weights
};

}  // namespace

std::unique_ptr<InferencePlan> make_fcnn_plan(const Fcnn& model) {
  return std::make_unique<FcnnPlan>(model);
}

std::unique_ptr<InferencePlan> make_transformer_plan(const HandTransformer& model) {
  return std::make_unique<TransformerPlan>(model);
}

}  // namespace handretarget::legacy
