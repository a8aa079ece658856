// Multi-head scaled dot-product attention on flattened sequences.
//
// q, k, v are [B*T, D] with row b*T + t holding time step t of sample b, and D = heads * dh;
// head h uses columns h*dh .. h*dh+dh-1 (the split torch.nn.MultiheadAttention makes). For
// every (b, h): out = dropout(softmax(Q K^T / sqrt(dh) + mask)) V, with the causal mask, when
// on, hiding keys later than the query. Throws ShapeError for mismatched shapes or a D that
// heads does not divide.
#pragma once

#include "handretarget/core/random.h"
#include "handretarget/core/tensor.h"

namespace handretarget {

struct AttentionOptions {
  bool causal = false;
  // Dropout on the attention weights (torch's MultiheadAttention dropout); used only when
  // training is true, and then rng must be set.
  float dropout = 0.0f;
  bool training = false;
  Rng* rng = nullptr;
};

// q:[B*T,D] k:[B*T,D] v:[B*T,D] -> [B*T,D]   rows b*T + t
Tensor attention(const Tensor& q, const Tensor& k, const Tensor& v, Index batch, Index seq,
                 Index heads, const AttentionOptions& options = {});

}  // namespace handretarget
