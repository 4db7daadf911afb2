#pragma once
// A seeded, reproducible random generator (xoshiro256**, seeded through splitmix64).
// The same seed gives the same numbers on every machine and at every thread count:
// tensors are filled sequentially, in row-major order. std::normal_distribution is not
// used because its output differs between standard libraries.
#include <cstdint>

#include "tensor/tensor.h"

namespace mograd {

// Everything a Generator is, for checkpoints: restoring it continues the same stream.
struct GeneratorState {
  std::uint64_t words[4];
  double spare_normal;
  bool has_spare;
};

class Generator {
 public:
  explicit Generator(std::uint64_t seed = 0x6d6f67726164ULL);
  void seed(std::uint64_t s);

  std::uint64_t next_u64();
  double uniform();                      // [0, 1)
  double uniform(double lo, double hi);  // [lo, hi)
  double normal();                       // mean 0, std 1 (Box-Muller)
  bool bernoulli(double p);
  std::uint64_t below(std::uint64_t n);  // uniform integer in [0, n), unbiased

  GeneratorState state() const;
  void set_state(const GeneratorState& state);

 private:
  std::uint64_t s_[4];
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

// The process-wide generator that layers fall back on; seed it with manual_seed.
Generator& default_generator();
void manual_seed(std::uint64_t seed);

Tensor rand_uniform(const Shape& shape, double lo, double hi, Generator& gen, Dtype dtype = Dtype::f32);
Tensor rand_normal(const Shape& shape, double mean, double stddev, Generator& gen, Dtype dtype = Dtype::f32);
// 1 with probability p, else 0.
Tensor rand_bernoulli(const Shape& shape, double p, Generator& gen, Dtype dtype = Dtype::f32);

}  // namespace mograd
