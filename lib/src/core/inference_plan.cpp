#include "handretarget/core/inference_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/inference_kernels.h"
#include "core/inference_matvec.h"
#include "handretarget/core/plan_program.h"
#include "handretarget/core/errors.h"

namespace handretarget {

namespace {

using inference::PackedDense;

static_assert(static_cast<int>(PlanAct::leaky_relu) == static_cast<int>(inference::Act::leaky_relu) &&
              static_cast<int>(PlanAct::gelu) == static_cast<int>(inference::Act::gelu));

std::string shape_str(const PlanValue& v) {
  return "[" + std::to_string(v.rows()) + "," + std::to_string(v.cols()) + "]";
}

// A step as run() reads it: PlanStep without its weights (those live in dense_ and consts_).
struct Step {
  PlanStepKind kind = PlanStepKind::copy;
  PlanRef x, y, r, k, v, scratch;
  Index rows = 0, cols = 0;
  int index = -1;   // dense: its layer; affine / layer_norm / add_rows: first constant
  inference::Act act = inference::Act::none;
  float slope = 0.0f, eps = 0.0f;
  Index heads = 0, keys = 0;
  const PlanKernel* kernel = nullptr;
};

Index aligned(Index floats) { return (floats + inference::kPanel - 1) / inference::kPanel * inference::kPanel; }

// Workspace places: a buffer lives from the first step that touches it to the last, and
// buffers whose lives do not overlap share a place (the smallest free one that fits). A buffer
// first written by a step never shares with one that step reads, so a dense step's output
// cannot overlap its input. Buffer 0 (the input) and the output get none (-1).
std::vector<Index> place_buffers(const PlanProgram& p, Index& total) {
  const std::size_t n = p.buffers.size();
  std::vector<std::size_t> first(n, p.steps.size()), last(n, 0);
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    const PlanStep& s = p.steps[i];
    for (const PlanRef* r : {&s.x, &s.y, &s.r, &s.k, &s.v, &s.scratch}) {
      if (r->buf < 0) continue;
      const auto b = static_cast<std::size_t>(r->buf);
      first[b] = std::min(first[b], i);
      last[b] = std::max(last[b], i);
    }
  }
  std::vector<Index> offsets(n, -1), place_floats(n, 0);
  std::vector<std::pair<Index, Index>> free_places;  // (floats, offset)
  total = 0;
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    for (std::size_t b = 1; b < n; ++b) {
      if (first[b] != i || static_cast<int>(b) == p.output_buffer) continue;
      const Index need = aligned(p.buffers[b]);
      auto best = free_places.end();
      for (auto it = free_places.begin(); it != free_places.end(); ++it) {
        if (it->first >= need && (best == free_places.end() || it->first < best->first)) best = it;
      }
      if (best != free_places.end()) {
        place_floats[b] = best->first;
        offsets[b] = best->second;
        free_places.erase(best);
      } else {
        place_floats[b] = need;
        offsets[b] = total;
        total += need;
      }
    }
    for (std::size_t b = 1; b < n; ++b) {
      if (last[b] == i && offsets[b] >= 0) free_places.emplace_back(place_floats[b], offsets[b]);
    }
  }
  return offsets;
}

class BuiltPlan final : public InferencePlan {
 public:
  explicit BuiltPlan(const PlanProgram& p)
      : in_(p.input_floats), out_(p.output_floats()), output_buf_(p.output_buffer) {
    offsets_ = place_buffers(p, workspace_floats_);
    for (const PlanStep& ps : p.steps) {
      Step s;
      s.kind = ps.kind;
      s.x = ps.x;
      s.y = ps.y;
      s.r = ps.r;
      s.k = ps.k;
      s.v = ps.v;
      s.scratch = ps.scratch;
      s.rows = ps.rows;
      s.cols = ps.cols;
      s.act = static_cast<inference::Act>(ps.act);
      s.slope = ps.slope;
      s.eps = ps.eps;
      s.heads = ps.heads;
      s.keys = ps.keys;
      switch (ps.kind) {
        case PlanStepKind::dense:
          s.index = static_cast<int>(dense_.size());
          dense_.emplace_back(ps.w, ps.b.data());
          break;
        case PlanStepKind::affine:
        case PlanStepKind::layer_norm:
          s.index = static_cast<int>(consts_.size());
          consts_.push_back(ps.c0);
          consts_.push_back(ps.c1);
          break;
        case PlanStepKind::add_rows:
          s.index = static_cast<int>(consts_.size());
          consts_.push_back(ps.c0);
          break;
        case PlanStepKind::kernel:
          kernels_.push_back(ps.kernel);
          s.kernel = ps.kernel.get();
          break;
        case PlanStepKind::attention:
        case PlanStepKind::copy:
          break;
      }
      steps_.push_back(s);
    }
    // One weight stream in the order the steps read it (the lowering's order).
    std::vector<PackedDense*> order;
    for (PackedDense& d : dense_) order.push_back(&d);
    arena_.pack(order);
  }

  Index input_size() const override { return in_; }
  Index output_size() const override { return out_; }

  struct Buffers : Workspace {
    Eigen::VectorXf floats;
    std::vector<float*> at;  // each buffer's first float (input and output set per run)
  };
  std::unique_ptr<Workspace> make_workspace() const override {
    auto ws = std::make_unique<Buffers>();
    ws->floats = Eigen::VectorXf::Zero(workspace_floats_ + inference::kPanel);
    const auto misaligned = reinterpret_cast<std::uintptr_t>(ws->floats.data()) % 64;
    float* base = ws->floats.data() + (misaligned == 0 ? 0 : (64 - misaligned) / sizeof(float));
    ws->at.resize(offsets_.size());
    for (std::size_t b = 0; b < offsets_.size(); ++b) ws->at[b] = offsets_[b] < 0 ? nullptr : base + offsets_[b];
    return ws;
  }

  void run(const float* x, float* y, Workspace& workspace) const override {
    auto& ws = static_cast<Buffers&>(workspace);
    // The input buffer is never written: the builder copies before any in-place step.
    ws.at[0] = const_cast<float*>(x);
    ws.at[static_cast<std::size_t>(output_buf_)] = y;
    const cpu::KernelTable& kt = cpu::kernels();
    auto p = [&ws](const PlanRef& r) { return ws.at[static_cast<std::size_t>(r.buf)] + r.off; };
    for (const Step& s : steps_) {
      switch (s.kind) {
        case PlanStepKind::dense:
          inference::dense_rows(kt, dense_[static_cast<std::size_t>(s.index)], p(s.x), s.rows,
                                s.x.stride, p(s.y), s.y.stride, s.r.buf >= 0 ? p(s.r) : nullptr,
                                s.r.stride, s.act, s.slope);
          break;
        case PlanStepKind::affine: {
          const Eigen::VectorXf& sc = consts_[static_cast<std::size_t>(s.index)];
          const Eigen::VectorXf& sh = consts_[static_cast<std::size_t>(s.index) + 1];
          for (Index r = 0; r < s.rows; ++r) {
            Eigen::Map<Eigen::ArrayXf>(p(s.y) + r * s.y.stride, s.cols) =
                Eigen::Map<const Eigen::ArrayXf>(p(s.x) + r * s.x.stride, s.cols) * sc.array() + sh.array();
          }
          break;
        }
        case PlanStepKind::layer_norm:
          inference::layer_norm_rows(p(s.x), s.rows, s.cols, consts_[static_cast<std::size_t>(s.index)],
                                     consts_[static_cast<std::size_t>(s.index) + 1], s.eps);
          break;
        case PlanStepKind::add_rows:
          Eigen::Map<Matrix>(p(s.x), s.rows, s.cols) +=
              Eigen::Map<const Matrix>(consts_[static_cast<std::size_t>(s.index)].data(), s.rows, s.cols);
          break;
        case PlanStepKind::attention:
          attention(s, p(s.x), p(s.k), p(s.v), p(s.y), p(s.scratch));
          break;
        case PlanStepKind::copy:
          for (Index r = 0; r < s.rows; ++r) {
            std::memcpy(p(s.y) + r * s.y.stride, p(s.x) + r * s.x.stride,
                        sizeof(float) * static_cast<std::size_t>(s.cols));
          }
          break;
        case PlanStepKind::kernel:
          s.kernel->run(p(s.x), p(s.y));
          break;
      }
    }
  }

 private:
  // Rows of q (s.rows) over s.keys rows of k and v, each [.., s.cols] with its own stride.
  static void attention(const Step& s, const float* q, const float* k, const float* v, float* o,
                        float* scratch) {
    const Index d = s.cols, dh = d / s.heads;
    const float scale = 1.0f / std::sqrt(static_cast<float>(dh));
    using Row = Eigen::Map<const Eigen::RowVectorXf>;
    Eigen::Map<Eigen::VectorXf> pr(scratch, s.keys);
    for (Index i = 0; i < s.rows; ++i) {
      for (Index hd = 0; hd < s.heads; ++hd) {
        const Row qi(q + i * s.x.stride + hd * dh, dh);
        for (Index j = 0; j < s.keys; ++j) pr(j) = qi.dot(Row(k + j * s.k.stride + hd * dh, dh)) * scale;
        pr.array() = (pr.array() - pr.maxCoeff()).exp();
        pr /= pr.sum();
        Eigen::Map<Eigen::RowVectorXf> oi(o + i * s.y.stride + hd * dh, dh);
        oi.setZero();
        for (Index j = 0; j < s.keys; ++j) oi += pr(j) * Row(v + j * s.v.stride + hd * dh, dh);
      }
    }
  }

  Index in_, out_;
  std::vector<Step> steps_;
  std::vector<PackedDense> dense_;  // weights in arena_
  std::vector<Eigen::VectorXf> consts_;
  std::vector<std::shared_ptr<const PlanKernel>> kernels_;
  std::vector<Index> offsets_;      // per buffer, in the workspace; -1: input or output
  int output_buf_;
  Index workspace_floats_ = 0;
  inference::PackedArena arena_;
};

}  // namespace

PlanValue PlanValue::last_rows(Index n) const {
  if (n <= 0 || n > rows_) {
    throw ShapeError("plan: last_rows(" + std::to_string(n) + ") of " + shape_str(*this));
  }
  PlanValue v = *this;
  v.offset_ += (rows_ - n) * stride_;
  v.rows_ = n;
  return v;
}

PlanValue PlanValue::reshape(Index rows, Index cols) const {
  if (rows * cols != rows_ * cols_ || (rows_ > 1 && stride_ != cols_)) {
    throw ShapeError("plan: cannot view " + shape_str(*this) + " (row stride " +
                     std::to_string(stride_) + ") as [" + std::to_string(rows) + "," +
                     std::to_string(cols) + "]");
  }
  if (affine_ >= 0) throw std::logic_error("plan: reshape of a value with a pending affine");
  PlanValue v = *this;
  v.rows_ = rows;
  v.cols_ = cols;
  v.stride_ = cols;
  return v;
}

struct PlanBuilder::Impl {
  Index input_floats = 0;
  std::vector<Index> buffer_floats;  // 0: the input
  std::vector<int> versions;
  std::vector<std::pair<Eigen::VectorXf, Eigen::VectorXf>> affines;
  std::vector<PlanStep> steps;
  bool finished = false;

  PlanValue fresh(Index rows, Index cols) {
    PlanValue v;
    v.buffer_ = static_cast<int>(buffer_floats.size());
    v.rows_ = rows;
    v.cols_ = cols;
    v.stride_ = cols;
    buffer_floats.push_back(rows * cols);
    versions.push_back(0);
    return v;
  }
  void check(const PlanValue& v, const char* op) const {
    if (finished) throw std::logic_error(std::string("plan: ") + op + " after finish()");
    if (!v.defined() || v.buffer_ >= static_cast<int>(versions.size())) {
      throw std::logic_error(std::string("plan: ") + op + " of a value from no builder or another one");
    }
    if (v.version_ != versions[static_cast<std::size_t>(v.buffer_)]) {
      throw std::logic_error(std::string("plan: ") + op +
                             " reads a value that an in-place step has overwritten since");
    }
  }
  static PlanRef ref(const PlanValue& v) { return PlanRef{v.buffer_, v.offset_, v.stride_}; }
  // A step reading from's rows into to's.
  static PlanStep rowwise(PlanStepKind kind, const PlanValue& from, const PlanValue& to) {
    PlanStep s;
    s.kind = kind;
    s.x = ref(from);
    s.y = ref(to);
    s.rows = from.rows_;
    s.cols = from.cols_;
    return s;
  }
  void copy(const PlanValue& from, const PlanValue& to) { steps.push_back(rowwise(PlanStepKind::copy, from, to)); }
  // The value with its pending affine computed (a step into a fresh buffer), or v itself.
  PlanValue materialize(const PlanValue& v, const char* op) {
    check(v, op);
    if (v.affine_ < 0) return v;
    const PlanValue y = fresh(v.rows_, v.cols_);
    PlanStep s = rowwise(PlanStepKind::affine, v, y);
    s.c0 = affines[static_cast<std::size_t>(v.affine_)].first;
    s.c1 = affines[static_cast<std::size_t>(v.affine_)].second;
    steps.push_back(std::move(s));
    return y;
  }
  // v as one contiguous block of floats: itself, or a copy.
  PlanValue contiguous(const PlanValue& v, const char* op) {
    PlanValue w = materialize(v, op);
    if (w.rows_ > 1 && w.stride_ != w.cols_) {
      const PlanValue c = fresh(w.rows_, w.cols_);
      copy(w, c);
      w = c;
    }
    return w;
  }
  // For an in-place step: v itself when it may be overwritten (not the caller's input, rows
  // contiguous), else a copy. The result's buffer gets a new version.
  PlanValue writable(const PlanValue& v, const char* op) {
    PlanValue w = materialize(v, op);
    if (w.buffer_ == 0 || (w.rows_ > 1 && w.stride_ != w.cols_)) {
      const PlanValue c = fresh(w.rows_, w.cols_);
      copy(w, c);
      w = c;
    }
    w.version_ = ++versions[static_cast<std::size_t>(w.buffer_)];
    return w;
  }
};

PlanBuilder::PlanBuilder(Index input_floats) : impl_(std::make_unique<Impl>()) {
  if (input_floats <= 0) throw ShapeError("plan: the input needs at least one float");
  impl_->input_floats = input_floats;
  impl_->fresh(1, input_floats);
}

PlanBuilder::~PlanBuilder() = default;

PlanValue PlanBuilder::input() const {
  PlanValue v;
  v.buffer_ = 0;
  v.rows_ = 1;
  v.cols_ = v.stride_ = impl_->input_floats;
  v.version_ = impl_->versions[0];
  return v;
}

PlanValue PlanBuilder::dense(const PlanValue& x, const Matrix& w, const Matrix& bias,
                             const PlanDense& options) {
  Impl& m = *impl_;
  m.check(x, "dense");
  if (x.cols_ != w.cols() || (bias.size() != 0 && (bias.rows() != 1 || bias.cols() != w.rows()))) {
    throw ShapeError("plan: dense of x " + shape_str(x) + " by W [" + std::to_string(w.rows()) +
                     "," + std::to_string(w.cols()) + "] and bias [" + std::to_string(bias.rows()) +
                     "," + std::to_string(bias.cols()) + "]: x.cols must equal W.cols, bias be [1,out]");
  }
  PlanStep s;
  if (options.residual.defined()) {
    const PlanValue r = m.materialize(options.residual, "dense residual");
    if (r.rows_ != x.rows_ || r.cols_ != w.rows()) {
      throw ShapeError("plan: dense residual " + shape_str(r) + " for output [" +
                       std::to_string(x.rows_) + "," + std::to_string(w.rows()) + "]");
    }
    s.r = Impl::ref(r);
  }
  // A pending affine a*s + t on x folds into this layer: W (a*s + t) + b = (W diag(s)) a + (W t + b).
  Matrix wf = w;
  Eigen::VectorXf b = bias.size() != 0 ? Eigen::VectorXf(bias.row(0).transpose())
                                       : Eigen::VectorXf::Zero(w.rows());
  if (x.affine_ >= 0) {
    const auto& [sc, sh] = m.affines[static_cast<std::size_t>(x.affine_)];
    b.noalias() += wf * sh;
    wf = wf * sc.asDiagonal();
  }
  const PlanValue y = m.fresh(x.rows_, w.rows());
  s.kind = PlanStepKind::dense;
  s.x = Impl::ref(x);
  s.y = Impl::ref(y);
  s.rows = x.rows_;
  s.cols = x.cols_;
  s.act = options.act;
  s.slope = options.slope;
  s.w = std::move(wf);
  s.b = std::move(b);
  m.steps.push_back(std::move(s));
  return y;
}

PlanValue PlanBuilder::affine(const PlanValue& x, Eigen::VectorXf s, Eigen::VectorXf t) {
  PlanValue v = impl_->materialize(x, "affine");
  if (s.size() != v.cols_ || t.size() != v.cols_) {
    throw ShapeError("plan: affine of " + shape_str(v) + " with " + std::to_string(s.size()) +
                     " scales and " + std::to_string(t.size()) + " shifts");
  }
  v.affine_ = static_cast<int>(impl_->affines.size());
  impl_->affines.emplace_back(std::move(s), std::move(t));
  return v;
}

PlanValue PlanBuilder::layer_norm(const PlanValue& x, const Matrix& gamma, const Matrix& beta,
                                  float eps) {
  Impl& m = *impl_;
  if (gamma.size() != x.cols_ || beta.size() != x.cols_) {
    throw ShapeError("plan: layer_norm of " + shape_str(x) + " with " + std::to_string(gamma.size()) +
                     " weights and " + std::to_string(beta.size()) + " biases");
  }
  const PlanValue v = m.writable(x, "layer_norm");
  PlanStep s = Impl::rowwise(PlanStepKind::layer_norm, v, v);  // in place
  s.eps = eps;
  s.c0 = Eigen::Map<const Eigen::VectorXf>(gamma.data(), gamma.size());
  s.c1 = Eigen::Map<const Eigen::VectorXf>(beta.data(), beta.size());
  m.steps.push_back(std::move(s));
  return v;
}

PlanValue PlanBuilder::add_rows(const PlanValue& x, const Matrix& table) {
  Impl& m = *impl_;
  if (table.rows() != x.rows_ || table.cols() != x.cols_) {
    throw ShapeError("plan: add_rows of " + shape_str(x) + " and a table [" +
                     std::to_string(table.rows()) + "," + std::to_string(table.cols()) + "]");
  }
  const PlanValue v = m.writable(x, "add_rows");
  PlanStep s = Impl::rowwise(PlanStepKind::add_rows, v, v);  // in place
  s.c0 = Eigen::Map<const Eigen::VectorXf>(table.data(), table.size());
  m.steps.push_back(std::move(s));
  return v;
}

PlanValue PlanBuilder::attention(const PlanValue& q, const PlanValue& k, const PlanValue& v,
                                 Index heads) {
  Impl& m = *impl_;
  const PlanValue qm = m.materialize(q, "attention"), km = m.materialize(k, "attention"),
                  vm = m.materialize(v, "attention");
  if (km.cols_ != qm.cols_ || vm.cols_ != qm.cols_ || km.rows_ != vm.rows_ || heads <= 0 ||
      qm.cols_ % heads != 0) {
    throw ShapeError("plan: attention of q " + shape_str(qm) + ", k " + shape_str(km) + ", v " +
                     shape_str(vm) + " with " + std::to_string(heads) +
                     " heads: the widths must agree and be a multiple of heads, k and v have as many rows");
  }
  const PlanValue o = m.fresh(qm.rows_, qm.cols_);
  const PlanValue scratch = m.fresh(1, km.rows_);
  PlanStep s;
  s.kind = PlanStepKind::attention;
  s.x = Impl::ref(qm);
  s.k = Impl::ref(km);
  s.v = Impl::ref(vm);
  s.y = Impl::ref(o);
  s.scratch = Impl::ref(scratch);
  s.rows = qm.rows_;
  s.cols = qm.cols_;
  s.keys = km.rows_;
  s.heads = heads;
  m.steps.push_back(std::move(s));
  return o;
}

PlanValue PlanBuilder::concat_cols(const std::vector<PlanValue>& parts) {
  Impl& m = *impl_;
  if (parts.empty()) throw ShapeError("plan: concat_cols of no values");
  Index total = 0;
  for (const PlanValue& p : parts) {
    if (p.rows_ != parts[0].rows_) {
      throw ShapeError("plan: concat_cols of " + shape_str(parts[0]) + " and " + shape_str(p));
    }
    total += p.cols_;
  }
  if (parts.size() == 1) return parts[0];
  std::vector<PlanValue> ready;
  for (const PlanValue& p : parts) ready.push_back(m.materialize(p, "concat_cols"));
  const PlanValue y = m.fresh(parts[0].rows_, total);
  Index at = 0;
  for (const PlanValue& p : ready) {
    PlanValue dst = y;
    dst.offset_ = at;
    dst.cols_ = p.cols_;
    m.copy(p, dst);
    at += p.cols_;
  }
  return y;
}

PlanValue PlanBuilder::kernel(const PlanValue& x, std::shared_ptr<const PlanKernel> k) {
  Impl& m = *impl_;
  if (!k) throw std::logic_error("plan: kernel step without a kernel");
  const PlanValue v = m.contiguous(x, "kernel");
  if (v.rows_ * v.cols_ != k->input_floats() || k->output_floats() <= 0) {
    throw ShapeError("plan: kernel " + k->kind() + " takes " + std::to_string(k->input_floats()) +
                     " floats, given " + shape_str(v));
  }
  const PlanValue y = m.fresh(1, k->output_floats());
  PlanStep s;
  s.kind = PlanStepKind::kernel;
  s.x = Impl::ref(v);
  s.x.stride = v.rows_ * v.cols_;
  s.y = Impl::ref(y);
  s.rows = 1;
  s.cols = v.rows_ * v.cols_;
  s.kernel = std::move(k);
  m.steps.push_back(std::move(s));
  return y;
}

PlanProgram PlanBuilder::finish_program(const PlanValue& y) {
  Impl& m = *impl_;
  const PlanValue v = m.materialize(y, "finish");
  const Index out_floats = v.rows_ * v.cols_;
  // The output buffer is the caller's y: the step that made v writes there directly when v is a
  // whole buffer of its own, else v is copied.
  int out_buf = v.buffer_;
  if (v.buffer_ == 0 || v.offset_ != 0 || (v.rows_ > 1 && v.stride_ != v.cols_) ||
      m.buffer_floats[static_cast<std::size_t>(v.buffer_)] != out_floats) {
    const PlanValue c = m.fresh(v.rows_, v.cols_);
    m.copy(v, c);
    out_buf = c.buffer_;
  }
  m.finished = true;
  PlanProgram p;
  p.input_floats = m.input_floats;
  p.buffers = std::move(m.buffer_floats);
  p.output_buffer = out_buf;
  p.steps = std::move(m.steps);
  return p;
}

std::unique_ptr<InferencePlan> PlanBuilder::finish(const PlanValue& y) { return make_plan(finish_program(y)); }

std::unique_ptr<InferencePlan> make_plan(const PlanProgram& program) {
  return std::make_unique<BuiltPlan>(program);
}

}  // namespace handretarget
