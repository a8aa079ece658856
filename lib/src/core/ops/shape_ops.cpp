#include "handretarget/core/ops/shape_ops.h"

#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

// x:[r,c] -> [rows,cols]
Tensor reshape(const Tensor& x, Index rows, Index cols) {
  if (rows < 0 || cols < 0 || rows * cols != x.shape().numel()) {
    throw_shape_error("reshape", "x", x.shape(), "target", {rows, cols},
                      "the element counts must match");
  }
  Matrix out = ConstMatrixMap(x.value().data(), rows, cols);
  return Tensor::make_result("reshape", std::move(out), {x}, [](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad(ConstMatrixMap(g.data(), in[0].rows(), in[0].cols()));
  });
}

// x:[n,c] -> [n,count]
Tensor slice_cols(const Tensor& x, Index start, Index count) {
  if (start < 0 || count < 0 || start + count > x.cols()) {
    throw_shape_error("slice_cols", "x", x.shape(), "slice [start,count]", {start, count},
                      "start + count must not exceed x.cols");
  }
  Matrix out = x.value().middleCols(start, count);
  return Tensor::make_result("slice_cols", std::move(out), {x},
                             [start, count](Inputs& in, const Matrix& g) {
                               if (!in[0].requires_grad()) return;
                               Matrix dx = Matrix::Zero(in[0].rows(), in[0].cols());
                               dx.middleCols(start, count) = g;
                               in[0].accumulate_grad(dx);
                             });
}

// parts: [n,c_i] -> [n, sum c_i]
Tensor concat_cols(const std::vector<Tensor>& parts) {
  if (parts.empty()) throw ShapeError("concat_cols: needs at least one tensor");
  Index cols = 0;
  for (const Tensor& p : parts) {
    if (p.rows() != parts[0].rows()) {
      throw_shape_error("concat_cols", "first part", parts[0].shape(), "another part", p.shape(),
                        "all parts must have the same row count");
    }
    cols += p.cols();
  }
  Matrix out(parts[0].rows(), cols);
  Index at = 0;
  for (const Tensor& p : parts) {
    out.middleCols(at, p.cols()) = p.value();
    at += p.cols();
  }
  return Tensor::make_result("concat_cols", std::move(out), Inputs(parts.begin(), parts.end()),
                             [](Inputs& in, const Matrix& g) {
                               Index off = 0;
                               for (Tensor& p : in) {
                                 p.accumulate_grad(g.middleCols(off, p.cols()));
                                 off += p.cols();
                               }
                             });
}

// x:[B*T,D] table:[T,D] -> [B*T,D]
Tensor add_row_table(const Tensor& x, const Matrix& table) {
  const Index t = table.rows();
  if (t == 0 || table.cols() != x.cols() || x.rows() % t != 0) {
    throw_shape_error("add_row_table", "x", x.shape(), "table", {table.rows(), table.cols()},
                      "x must be [B*T,D] for a [T,D] table");
  }
  Matrix out = x.value();
  for (Index r0 = 0; r0 < out.rows(); r0 += t) out.middleRows(r0, t) += table;
  return Tensor::make_result("add_row_table", std::move(out), {x},
                             [](Inputs& in, const Matrix& g) { in[0].accumulate_grad(g); });
}

}  // namespace handretarget
