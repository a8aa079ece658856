#include "handretarget/core/ops/matmul.h"

#include "core/cpu/dispatch.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/parallel.h"

namespace handretarget {

// a:[n,k] b:[k,m] -> [n,m]
Tensor matmul(const Tensor& a, const Tensor& b) {
  if (a.cols() != b.rows()) {
    throw_shape_error("matmul", "a", a.shape(), "b", b.shape(), "a.cols must equal b.rows");
  }
  Matrix out(a.rows(), b.cols());
  const long n = a.rows(), k = a.cols(), m = b.cols();
  cpu::gemm(false, false, n, m, k, a.value().data(), k, b.value().data(), m, out.data(), m, false);
  return Tensor::make_result("matmul", std::move(out), {a, b}, [](Inputs& in, const Matrix& g) {
    const Matrix& av = in[0].value();
    const Matrix& bv = in[1].value();
    if (in[0].requires_grad()) {  // g b^T
      Matrix d(av.rows(), av.cols());
      cpu::gemm(false, true, d.rows(), d.cols(), g.cols(), g.data(), g.cols(), bv.data(),
                bv.cols(), d.data(), d.cols(), false);
      in[0].accumulate_grad(d);
    }
    if (in[1].requires_grad()) {  // a^T g
      Matrix d(bv.rows(), bv.cols());
      cpu::gemm(true, false, d.rows(), d.cols(), g.rows(), av.data(), av.cols(), g.data(),
                g.cols(), d.data(), d.cols(), false);
      in[1].accumulate_grad(d);
    }
  });
}

namespace {

void check_linear(const char* op, const Tensor& x, const Tensor& w, const Tensor& b) {
  if (x.cols() != w.cols()) {
    throw_shape_error(op, "x", x.shape(), "weight", w.shape(),
                      "x.cols must equal weight.cols (weight is [out,in])");
  }
  if (b.defined() && (b.rows() != 1 || b.cols() != w.rows())) {
    throw_shape_error(op, "weight", w.shape(), "bias", b.shape(), "bias must be [1,out]");
  }
}

// Parts split along a feature dimension and keep it a multiple of this (one AVX-512 register of
// floats), so every part starts on a whole SIMD panel.
constexpr long kFeatureAlign = 16;

// out = act(x w^T + b), split by output features over the scope's threads: each part multiplies
// the whole (small) batch by its own rows of w, so no part packs the weights another part packs,
// and applies the bias and the activation to its block while it is still in cache. The products
// run on the dispatched kernels (core/cpu): plain row-major pointers, strides and sizes.
Matrix linear_forward(const Matrix& x, const Matrix& w, const Tensor& b, bool leaky, float slope) {
  Matrix out(x.rows(), w.rows());
  const long in = x.cols(), ld = out.cols();
  parallel_ranges(w.rows(), kFeatureAlign, [&](long c0, long c1) {
    // Starting from the broadcast bias and accumulating saves a zero-fill and a bias pass.
    const cpu::KernelTable& kt = cpu::kernels();
    if (b.defined()) kt.fill_rows(out.data() + c0, x.rows(), c1 - c0, ld, b.value().data() + c0);
    cpu::gemm(kt, false, true, x.rows(), c1 - c0, in, x.data(), in, w.data() + c0 * in, in,
              out.data() + c0, ld, b.defined());
    if (leaky) kt.leaky_relu(out.data() + c0, x.rows(), c1 - c0, ld, slope);
  });
  return out;
}

// Gradients of y = x w^T + b for dy = g: dx = g w (split by input features, i.e. columns of w),
// dw = g^T x and db = colsum(g) (split by output features, i.e. rows of w), each written in place
// into the parameter's buffer. Every split partitions w, the large operand. The two products are
// independent and equally large (n*in*out multiply-adds each), so with two threads one computes
// dx and the other dw whole: one parallel region per layer instead of two, and no thread packs
// the operands the other packs (splitting each product lost more to that than it gained).
void linear_backward(Inputs& in, const Matrix& g) {
  const Tensor& x = in[0];
  const Tensor& w = in[1];
  bool assign_x = false, assign_w = false, assign_b = false;
  Matrix* dx = x.requires_grad() ? x.grad_for_write(&assign_x) : nullptr;
  Matrix* dw = w.requires_grad() ? w.grad_for_write(&assign_w) : nullptr;
  Matrix* db = in.size() > 2 && in[2].requires_grad() ? in[2].grad_for_write(&assign_b) : nullptr;
  const long n_in = w.cols(), n_out = g.cols(), batch = g.rows();
  const auto dx_part = [&](long c0, long c1) {  // dx[:, c0:c1] (+)= g w[:, c0:c1]
    cpu::gemm(false, false, batch, c1 - c0, n_out, g.data(), n_out, w.value().data() + c0, n_in,
              dx->data() + c0, n_in, !assign_x);
  };
  const auto dwb_part = [&](long o0, long o1) {
    if (dw != nullptr) {  // dw[o0:o1, :] (+)= g[:, o0:o1]^T x
      cpu::gemm(true, false, o1 - o0, n_in, batch, g.data() + o0, n_out, x.value().data(), n_in,
                dw->data() + o0 * n_in, n_in, !assign_w);
    }
    if (db != nullptr) {
      cpu::kernels().column_sums(g.data() + o0, batch, o1 - o0, n_out, db->data() + o0, !assign_b);
    }
  };
  const bool want_w = dw != nullptr || db != nullptr;
  if (dx != nullptr && want_w) {
    parallel_ranges2(w.cols(), dx_part, g.cols(), dwb_part, kFeatureAlign);
  } else if (dx != nullptr) {
    parallel_ranges(w.cols(), kFeatureAlign, dx_part);
  } else if (want_w) {
    parallel_ranges(g.cols(), kFeatureAlign, dwb_part);
  }
}

}  // namespace

// x:[n,in] w:[out,in] b:[1,out] -> [n,out]
Tensor linear(const Tensor& x, const Tensor& w, const Tensor& b) {
  check_linear("linear", x, w, b);
  Inputs inputs{x, w};
  if (b.defined()) inputs.push_back(b);
  return Tensor::make_result("linear", linear_forward(x.value(), w.value(), b, false, 0.0f),
                             std::move(inputs), linear_backward);
}

// x:[n,in] w:[out,in] b:[1,out] -> [n,out]
Tensor linear_leaky_relu(const Tensor& x, const Tensor& w, const Tensor& b, float slope) {
  // With slope >= 0 the output's sign is the pre-activation's, so backward needs only the
  // output; a negative slope (not a LeakyReLU anyone uses) takes the two-op path.
  if (!(slope >= 0.0f)) return leaky_relu(linear(x, w, b), slope);
  check_linear("linear_leaky_relu", x, w, b);
  Inputs inputs{x, w};
  if (b.defined()) inputs.push_back(b);
  return Tensor::make_result(
      "linear_leaky_relu", linear_forward(x.value(), w.value(), b, true, slope), std::move(inputs),
      [slope](Inputs& in, const Matrix& out, const Matrix& g) {
        Matrix dpre(g.rows(), g.cols());
        cpu::kernels().leaky_relu_backward(out.data(), g.data(), dpre.data(), g.size(), slope);
        linear_backward(in, dpre);
      });
}

}  // namespace handretarget
