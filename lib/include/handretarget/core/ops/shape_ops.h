// Reshaping, column slicing and concatenation, and adding a constant table per sequence.
//
// Sequence data of batch B, length T and width D lives as [B*T, D] with row b*T + t. The same
// row-major memory read as [B, T*D] holds one sample per row, frame t in columns t*D..t*D+D-1,
// so reshape() between the two is a plain copy of the buffer.
#pragma once

#include <vector>

#include "handretarget/core/tensor.h"

namespace handretarget {

// x:[r,c] -> [rows,cols]   same row-major order; ShapeError unless rows*cols == r*c.
Tensor reshape(const Tensor& x, Index rows, Index cols);
// x:[n,c] -> [n,count]   columns start..start+count-1; ShapeError if out of range.
Tensor slice_cols(const Tensor& x, Index start, Index count);
// parts: [n,c_i] each -> [n, sum c_i]   in order; ShapeError if the row counts differ.
Tensor concat_cols(const std::vector<Tensor>& parts);
// x:[B*T,D] table:[T,D] -> [B*T,D]   row b*T + t gets table row t added (e.g. positional
// encodings); the table is a constant and gets no gradient. ShapeError unless x.rows is a
// multiple of T and the widths agree.
Tensor add_row_table(const Tensor& x, const Matrix& table);

}  // namespace handretarget
