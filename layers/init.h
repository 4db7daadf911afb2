#pragma once
// Initialisation like PyTorch's defaults, from a seeded generator:
//   Linear / Conv1D weights: Kaiming-uniform with a = √5, i.e. U(−1/√fan_in, 1/√fan_in)
//   biases:                  U(−1/√fan_in, 1/√fan_in)
//   recurrent weights/biases U(−1/√hidden, 1/√hidden)
#include "tensor/random.h"

namespace mograd {

// U(−bound, bound)
Tensor uniform_init(const Shape& shape, double bound, Generator& gen, Dtype dtype = Dtype::f32);
// Kaiming-uniform with PyTorch's default a = √5: bound = √(6 / ((1 + a²)·fan_in)) = 1/√fan_in.
Tensor kaiming_uniform(const Shape& shape, std::int64_t fan_in, Generator& gen, Dtype dtype = Dtype::f32);
// The bias bound PyTorch uses for Linear and Conv: 1/√fan_in.
Tensor fan_in_uniform(const Shape& shape, std::int64_t fan_in, Generator& gen, Dtype dtype = Dtype::f32);

}  // namespace mograd
