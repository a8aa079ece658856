#include "handretarget/core/ops/geometry.h"

#include <cmath>
#include <memory>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/reduce.h"

namespace handretarget {

namespace {

// Shape::str() inlined into these messages trips GCC 12's -Wrestrict false positive (PR 105329).
std::string shape_of(const Tensor& t) {
  std::string s = "[";
  s += std::to_string(t.rows());
  s += ",";
  s += std::to_string(t.cols());
  s += "]";
  return s;
}

void require_triples(const char* op, const char* name, const Tensor& x) {
  if (x.cols() % 3 != 0) {
    throw ShapeError(std::string(op) + ": " + name + " is " + shape_of(x) +
                     "; columns must be a multiple of 3 (3-vectors)");
  }
}

void require_same(const char* op, const Tensor& a, const Tensor& b) {
  if (a.shape() != b.shape())
    throw_shape_error(op, "a", a.shape(), "b", b.shape(), "shapes must match");
}

// s:[n,3k] paired with c:[n,k].
void require_per_vector(const char* op, const char* name_x, const Tensor& x, const char* name_s,
                        const Tensor& s) {
  require_triples(op, name_x, x);
  if (s.rows() != x.rows() || 3 * s.cols() != x.cols()) {
    throw_shape_error(op, name_x, x.shape(), name_s, s.shape(),
                      "the second must be [n,k] for a first of [n,3k]");
  }
}

std::vector<Index> strided_columns(Index groups, Index stride, Index offset, Index width) {
  std::vector<Index> cols;
  cols.reserve(groups * width);
  for (Index g = 0; g < groups; ++g) {
    for (Index c = 0; c < width; ++c) cols.push_back(g * stride + offset + c);
  }
  return cols;
}

}  // namespace

Tensor gather_columns(const Tensor& x, const std::vector<Index>& cols) {
  for (Index c : cols) {
    if (c < 0 || c >= x.cols()) {
      throw ShapeError("gather_columns: x is " + shape_of(x) + ", column index " +
                       std::to_string(c) + " is out of range");
    }
  }
  Matrix out(x.rows(), static_cast<Index>(cols.size()));
  for (Index c = 0; c < out.cols(); ++c) out.col(c) = x.value().col(cols[c]);
  return Tensor::make_result("gather_columns", std::move(out), {x},
                             [cols](Inputs& in, const Matrix& g) {
                               if (!in[0].requires_grad()) return;
                               Matrix dx = Matrix::Zero(in[0].rows(), in[0].cols());
                               for (Index c = 0; c < g.cols(); ++c) dx.col(cols[c]) += g.col(c);
                               in[0].accumulate_grad(dx);
                             });
}

Tensor normalize3(const Tensor& x, float eps) {
  require_triples("normalize3", "x", x);
  const Index n = x.rows(), k = x.cols() / 3;
  auto norms = std::make_shared<Matrix>(n, k);  // max(|v|, eps), what backward divides by
  Matrix out(n, 3 * k);
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) {
      const Eigen::RowVector3f v = x.value().row(i).segment<3>(3 * j);
      const float m = std::max(v.norm(), eps);
      (*norms)(i, j) = m;
      out.row(i).segment<3>(3 * j) = v / m;
    }
  }
  return Tensor::make_result(
      "normalize3", std::move(out), {x}, [norms, eps](Inputs& in, const Matrix& g) {
        if (!in[0].requires_grad()) return;
        Matrix dx(g.rows(), g.cols());
        for (Index i = 0; i < g.rows(); ++i) {
          for (Index j = 0; j < norms->cols(); ++j) {
            const float m = (*norms)(i, j);
            const Eigen::RowVector3f gj = g.row(i).segment<3>(3 * j);
            const Eigen::RowVector3f yj = in[0].value().row(i).segment<3>(3 * j) / m;
            // d(v/|v|) = (I - y y^T) / |v|; below eps the op is v / eps, a plain scaling.
            if (m > eps) {
              dx.row(i).segment<3>(3 * j) = (gj - gj.dot(yj) * yj) / m;
            } else {
              dx.row(i).segment<3>(3 * j) = gj / m;
            }
          }
        }
        in[0].accumulate_grad(dx);
      });
}

Tensor cross3(const Tensor& a, const Tensor& b) {
  require_same("cross3", a, b);
  require_triples("cross3", "a", a);
  const Index n = a.rows(), k = a.cols() / 3;
  Matrix out(n, 3 * k);
  auto cross_into = [](const Matrix& u, const Matrix& v, Matrix& o, Index i, Index j) {
    const Index c = 3 * j;
    o(i, c) = u(i, c + 1) * v(i, c + 2) - u(i, c + 2) * v(i, c + 1);
    o(i, c + 1) = u(i, c + 2) * v(i, c) - u(i, c) * v(i, c + 2);
    o(i, c + 2) = u(i, c) * v(i, c + 1) - u(i, c + 1) * v(i, c);
  };
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) cross_into(a.value(), b.value(), out, i, j);
  }
  return Tensor::make_result("cross3", std::move(out), {a, b},
                             [cross_into, n, k](Inputs& in, const Matrix& g) {
                               // L = g.(a x b) = a.(b x g) = b.(g x a)
                               Matrix d(n, 3 * k);
                               if (in[0].requires_grad()) {
                                 for (Index i = 0; i < n; ++i) {
                                   for (Index j = 0; j < k; ++j)
                                     cross_into(in[1].value(), g, d, i, j);
                                 }
                                 in[0].accumulate_grad(d);
                               }
                               if (in[1].requires_grad()) {
                                 for (Index i = 0; i < n; ++i) {
                                   for (Index j = 0; j < k; ++j)
                                     cross_into(g, in[0].value(), d, i, j);
                                 }
                                 in[1].accumulate_grad(d);
                               }
                             });
}

Tensor dot3(const Tensor& a, const Tensor& b) {
  require_same("dot3", a, b);
  require_triples("dot3", "a", a);
  const Index n = a.rows(), k = a.cols() / 3;
  Matrix out(n, k);
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) {
      out(i, j) = a.value().row(i).segment<3>(3 * j).dot(b.value().row(i).segment<3>(3 * j));
    }
  }
  return Tensor::make_result("dot3", std::move(out), {a, b}, [n, k](Inputs& in, const Matrix& g) {
    for (int t = 0; t < 2; ++t) {
      if (!in[t].requires_grad()) continue;
      const Matrix& other = in[1 - t].value();
      Matrix d(n, 3 * k);
      for (Index i = 0; i < n; ++i) {
        for (Index j = 0; j < k; ++j)
          d.row(i).segment<3>(3 * j) = g(i, j) * other.row(i).segment<3>(3 * j);
      }
      in[t].accumulate_grad(d);
    }
  });
}

Tensor scale3(const Tensor& x, const Tensor& s) {
  require_per_vector("scale3", "x", x, "s", s);
  const Index n = x.rows(), k = s.cols();
  Matrix out(n, 3 * k);
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j)
      out.row(i).segment<3>(3 * j) = s.value()(i, j) * x.value().row(i).segment<3>(3 * j);
  }
  return Tensor::make_result("scale3", std::move(out), {x, s}, [n, k](Inputs& in, const Matrix& g) {
    const Matrix& xv = in[0].value();
    const Matrix& sv = in[1].value();
    if (in[0].requires_grad()) {
      Matrix dx(n, 3 * k);
      for (Index i = 0; i < n; ++i) {
        for (Index j = 0; j < k; ++j)
          dx.row(i).segment<3>(3 * j) = sv(i, j) * g.row(i).segment<3>(3 * j);
      }
      in[0].accumulate_grad(dx);
    }
    if (in[1].requires_grad()) {
      Matrix ds(n, k);
      for (Index i = 0; i < n; ++i) {
        for (Index j = 0; j < k; ++j)
          ds(i, j) = g.row(i).segment<3>(3 * j).dot(xv.row(i).segment<3>(3 * j));
      }
      in[1].accumulate_grad(ds);
    }
  });
}

Tensor atan2_norm3(const Tensor& s, const Tensor& c) {
  require_per_vector("atan2_norm3", "s", s, "c", c);
  const Index n = c.rows(), k = c.cols();
  Matrix out(n, k);
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < k; ++j) {
      // Double inside: |s|^2 of float values near 1e-20 would underflow in float.
      const double r = s.value().row(i).segment<3>(3 * j).cast<double>().norm();
      out(i, j) = static_cast<float>(std::atan2(r, double(c.value()(i, j))));
    }
  }
  return Tensor::make_result(
      "atan2_norm3", std::move(out), {s, c}, [n, k](Inputs& in, const Matrix& g) {
        const Matrix& sv = in[0].value();
        const Matrix& cv = in[1].value();
        Matrix ds = Matrix::Zero(n, 3 * k);
        Matrix dc = Matrix::Zero(n, k);
        for (Index i = 0; i < n; ++i) {
          for (Index j = 0; j < k; ++j) {
            const Eigen::Vector3d sj = sv.row(i).segment<3>(3 * j).cast<double>().transpose();
            const double r = sj.norm(), cj = cv(i, j), den = r * r + cj * cj;
            if (den == 0.0) continue;  // atan2(0, 0): no direction to descend; documented 0
            // d atan2(r, c) = (c dr - r dc) / (r^2 + c^2); dr/ds = s / |s|, taken as 0 at s = 0.
            dc(i, j) = static_cast<float>(-g(i, j) * r / den);
            if (r > 0.0) {
              ds.row(i).segment<3>(3 * j) =
                  (sj * (g(i, j) * cj / (den * r))).cast<float>().transpose();
            }
          }
        }
        in[0].accumulate_grad(ds);
        in[1].accumulate_grad(dc);
      });
}

Tensor unstandardize(const Tensor& x, const RowVector& mean, const RowVector& scale) {
  if (mean.cols() != x.cols() || scale.cols() != x.cols()) {
    throw_shape_error("unstandardize", "x", x.shape(), "mean", {1, mean.cols()},
                      "mean and scale must be [1,cols of x]");
  }
  return add(mul(x, Tensor(Matrix(scale))), Tensor(Matrix(mean)));
}

RotationColumns rot6d_to_matrix_rows(const Tensor& x) {
  if (x.cols() % 6 != 0) {
    throw ShapeError("rot6d_to_matrix_rows: x is " + shape_of(x) +
                     "; columns must be a multiple of 6 (6 per joint)");
  }
  const Index k = x.cols() / 6;
  const Tensor a1 = gather_columns(x, strided_columns(k, 6, 0, 3));
  const Tensor a2 = gather_columns(x, strided_columns(k, 6, 3, 3));
  const Tensor b1 = normalize3(a1);
  const Tensor b2 = normalize3(sub(a2, scale3(b1, dot3(b1, a2))));
  return {b1, b2, cross3(b1, b2)};
}

Tensor rotation_angle(const RotationColumns& a, const RotationColumns& b) {
  require_same("rotation_angle", a.c0, b.c0);
  const Tensor s = add(add(cross3(a.c0, b.c0), cross3(a.c1, b.c1)), cross3(a.c2, b.c2));
  const Tensor tr = add(add(dot3(a.c0, b.c0), dot3(a.c1, b.c1)), dot3(a.c2, b.c2));
  return atan2_norm3(s, add(tr, Tensor::constant(1, tr.cols(), -1.0f)));
}

Tensor quat_angle(const Tensor& p, const Tensor& q) {
  require_same("quat_angle", p, q);
  if (p.cols() % 4 != 0) {
    throw ShapeError("quat_angle: p is " + shape_of(p) +
                     "; columns must be a multiple of 4 (w, x, y, z per joint)");
  }
  const Index k = p.cols() / 4;
  const std::vector<Index> w_cols = strided_columns(k, 4, 0, 1),
                           v_cols = strided_columns(k, 4, 1, 3);
  const Tensor pw = gather_columns(p, w_cols), pv = gather_columns(p, v_cols);
  const Tensor qw = gather_columns(q, w_cols), qv = gather_columns(q, v_cols);
  // d = conj(p) q = (pw qw + pv.qv, pw qv - qw pv - pv x qv)
  const Tensor dw = add(mul(pw, qw), dot3(pv, qv));
  const Tensor dv = sub(sub(scale3(qv, pw), scale3(pv, qw)), cross3(pv, qv));
  // Double-angle form: sin t = 2 |dw| |dv|, cos t = dw^2 - |dv|^2 (times |p|^2 |q|^2), so no |dw|
  // is needed and q ~ -q costs nothing.
  return atan2_norm3(scale(scale3(dv, dw), 2.0f), sub(square(dw), dot3(dv, dv)));
}

Tensor geodesic_loss_rot6d(const Tensor& pred, const Tensor& target) {
  if (pred.shape() != target.shape()) {
    throw_shape_error("geodesic_loss_rot6d", "pred", pred.shape(), "target", target.shape(),
                      "shapes must match");
  }
  return mean(rotation_angle(rot6d_to_matrix_rows(pred), rot6d_to_matrix_rows(target.detach())));
}

Tensor geodesic_loss_quat(const Tensor& pred, const Tensor& target) {
  if (pred.shape() != target.shape()) {
    throw_shape_error("geodesic_loss_quat", "pred", pred.shape(), "target", target.shape(),
                      "shapes must match");
  }
  return mean(quat_angle(pred, target.detach()));
}

}  // namespace handretarget
