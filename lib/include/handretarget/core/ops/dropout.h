// Inverted dropout (PyTorch semantics): in training, zero each entry with probability p and
// scale survivors by 1/(1-p); in eval, the identity.
#pragma once

#include "handretarget/core/random.h"
#include "handretarget/core/tensor.h"

namespace handretarget {

// Fills n multipliers: 0 with probability p, else 1/(1-p). Draws one key from rng; entry i is
// decided by the top 24 bits of the i-th SplitMix64 output from that key, so the mask is the
// same for any thread count (the work splits over the current ScopedThreads).
void dropout_mask(float* mask, Index n, float p, Rng& rng);

// x:[n,m] -> [n,m]; p in [0,1). The mask comes from rng, so a seeded rng gives the same mask.
Tensor dropout(const Tensor& x, float p, bool training, Rng& rng);

}  // namespace handretarget
