#pragma once
// Test helpers for modules.
#include "layers/module.h"
#include "tensor/random.h"

namespace mograd::test {

// Every parameter drawn uniformly from [−bound, bound] (float32), as a trained model's
// weights might be: models that start from zeros (the cleaner's output layer) would hide
// most of what a test wants to see.
inline void randomize_parameters(Module& m, Generator& gen, double bound) {
  for (auto& [name, p] : m.named_parameters()) {
    Tensor t = p.value();
    float* v = t.data<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform(-bound, bound));
  }
}

}  // namespace mograd::test
