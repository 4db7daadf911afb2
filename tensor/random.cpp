#include "tensor/random.h"

#include <cmath>
#include <numbers>

namespace mograd {
namespace {

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

template <class Fill> Tensor fill_sequential(const Shape& shape, Dtype dtype, Fill next) {
  Tensor t = Tensor::empty(shape, dtype);
  dispatch(dtype, [&](auto tag) {
    using T = decltype(tag);
    T* p = t.data<T>();
    for (std::int64_t i = 0; i < t.numel(); ++i) p[i] = static_cast<T>(next());
  });
  return t;
}

}  // namespace

Generator::Generator(std::uint64_t s) { seed(s); }

void Generator::seed(std::uint64_t s) {
  for (auto& word : s_) word = splitmix64(s);
  has_spare_ = false;
}

std::uint64_t Generator::next_u64() {
  std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Generator::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
double Generator::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

double Generator::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_normal_;
  }
  double u1 = 1.0 - uniform();  // (0, 1]: log is finite
  double u2 = uniform();
  double r = std::sqrt(-2.0 * std::log(u1));
  spare_normal_ = r * std::sin(2.0 * std::numbers::pi * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * std::numbers::pi * u2);
}

bool Generator::bernoulli(double p) { return uniform() < p; }

std::uint64_t Generator::below(std::uint64_t n) {
  if (n == 0) fail("[random] below(0) has no value to return");
  std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;  // reject the biased tail
  std::uint64_t x;
  do x = next_u64();
  while (x >= limit);
  return x % n;
}

GeneratorState Generator::state() const {
  GeneratorState st{};
  for (int i = 0; i < 4; ++i) st.words[i] = s_[i];
  st.spare_normal = spare_normal_;
  st.has_spare = has_spare_;
  return st;
}

void Generator::set_state(const GeneratorState& st) {
  for (int i = 0; i < 4; ++i) s_[i] = st.words[i];
  spare_normal_ = st.spare_normal;
  has_spare_ = st.has_spare;
}

Generator& default_generator() {
  static Generator g;
  return g;
}

void manual_seed(std::uint64_t seed) { default_generator().seed(seed); }

Tensor rand_uniform(const Shape& shape, double lo, double hi, Generator& gen, Dtype dtype) {
  // A draw just below hi can round to hi itself in the tensor's type (for float32, about one
  // in 2^25): such draws step back by one value so that the range stays [lo, hi).
  const bool f32 = dtype == Dtype::f32;
  const double top = f32 ? static_cast<float>(hi) : hi;
  const double below = f32 ? std::nextafter(static_cast<float>(hi), static_cast<float>(lo)) : std::nextafter(hi, lo);
  const bool can_step = top > (f32 ? static_cast<float>(lo) : lo);
  return fill_sequential(shape, dtype, [&] {
    double v = gen.uniform(lo, hi);
    double stored = f32 ? static_cast<float>(v) : v;
    return can_step && stored >= top ? below : v;
  });
}

Tensor rand_normal(const Shape& shape, double mean, double stddev, Generator& gen, Dtype dtype) {
  return fill_sequential(shape, dtype, [&] { return mean + stddev * gen.normal(); });
}

Tensor rand_bernoulli(const Shape& shape, double p, Generator& gen, Dtype dtype) {
  if (p < 0.0 || p > 1.0) fail("[bernoulli] probability {} is outside [0, 1]", p);
  // Two draws per 64-bit word, each a 32-bit integer compared with p·2³² (p is off by less
  // than 2⁻³²): a double uniform() per element made the dropout masks 5 % of the cleaner's
  // training step.
  const std::uint64_t threshold = static_cast<std::uint64_t>(std::ldexp(p, 32));
  const auto keep = [threshold](std::uint64_t draw32) { return draw32 < threshold; };
  Tensor t = Tensor::empty(shape, dtype);
  dispatch(dtype, [&](auto tag) {
    using T = decltype(tag);
    T* v = t.data<T>();
    const std::int64_t n = t.numel();
    std::int64_t i = 0;
    for (; i + 1 < n; i += 2) {
      const std::uint64_t w = gen.next_u64();
      v[i] = keep(w & 0xffffffffULL) ? T(1) : T(0);
      v[i + 1] = keep(w >> 32) ? T(1) : T(0);
    }
    if (i < n) v[i] = keep(gen.next_u64() & 0xffffffffULL) ? T(1) : T(0);
  });
  return t;
}

}  // namespace mograd
