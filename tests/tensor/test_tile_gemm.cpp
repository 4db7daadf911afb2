// tensor/tile_gemm.h against products summed in float64, on this build's register tile
// (every ISA preset runs these: CMakePresets.json), at shapes that reach every row tail,
// packet tail and scalar column of the tile; and the bits do not depend on how the work
// is cut (the promise the LSTM and conv1d kernels split their threads on).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tensor/tile_gemm.h"
#include "tests/tensor/test_util.h"

namespace mograd {
namespace {

struct Product {
  std::int64_t m, n, depth;
};

// Rows 1..2 tiles + tails, columns crossing the single-row tile, whole tiles, packet tails
// and scalar columns, depths below, at and past the 128-deep block.
std::vector<Product> shapes() {
  const TileShape t = tile_shape<float>();
  const std::int64_t strip = t.packets * t.lanes, wide = t.single_row_packets * t.lanes;
  return {{1, 1, 1},           {1, wide + strip + 3, 7}, {t.rows, strip, 128},         {t.rows + 1, 2 * strip + t.lanes + 1, 129},
          {2 * t.rows - 1, 3, 300}, {37, 100, 64},       {5, wide * 2, 257},           {64, 512, 33}};
}

template <class T> std::vector<T> values(std::int64_t n, std::uint64_t seed) {
  std::vector<double> v = test::random_values(static_cast<std::size_t>(n), seed);
  return std::vector<T>(v.begin(), v.end());
}

// C = C0 + A·B in float64, with Σ|a·b| (the rounding's scale).
template <class T>
std::pair<std::vector<double>, std::vector<double>> reference(const Product& p, const std::vector<T>& a, std::int64_t a_row,
                                                              std::int64_t a_depth, const std::vector<T>& b,
                                                              const std::vector<T>& c0) {
  std::vector<double> c(c0.begin(), c0.end()), scale(c.size(), 0.0);
  for (std::int64_t r = 0; r < p.m; ++r)
    for (std::int64_t j = 0; j < p.n; ++j)
      for (std::int64_t d = 0; d < p.depth; ++d) {
        const double t = static_cast<double>(a[r * a_row + d * a_depth]) * b[d * p.n + j];
        c[r * p.n + j] += t;
        scale[r * p.n + j] += std::fabs(t);
      }
  return {c, scale};
}

template <class T> double tolerance() { return std::is_same_v<T, float> ? 1e-6 : 1e-14; }

template <class T> void check_modes(bool transposed) {
  for (const Product& p : shapes()) {
    const std::vector<T> a = values<T>(p.m * p.depth, 1), b = values<T>(p.depth * p.n, 2), c0 = values<T>(p.m * p.n, 3);
    // A row-major [m, depth], or read transposed from [depth, m].
    const std::int64_t a_row = transposed ? 1 : p.depth, a_depth = transposed ? p.m : 1;
    const StridedA<T> sa{a.data(), a_row, a_depth};
    const auto [with_c, scale] = reference<T>(p, a, a_row, a_depth, b, c0);
    const auto [alone, unused] = reference<T>(p, a, a_row, a_depth, b, std::vector<T>(c0.size(), T(0)));
    for (Into into : {Into::overwrite, Into::chain, Into::add}) {
      std::vector<T> c = c0;
      tile_gemm<T>(into, p.m, p.n, p.depth, sa, b.data(), p.n, c.data(), p.n);
      const std::vector<double>& want = into == Into::overwrite ? alone : with_c;
      for (std::size_t i = 0; i < c.size(); ++i)
        ASSERT_NEAR(c[i], want[i], tolerance<T>() * (scale[i] + 1)) << p.m << "x" << p.n << "x" << p.depth << " mode "
                                                                    << static_cast<int>(into) << " at " << i;
    }
  }
}

TEST(TileGemm, Float32MatchesFloat64InEveryMode) { check_modes<float>(false); }
TEST(TileGemm, Float64MatchesInEveryMode) { check_modes<double>(false); }
TEST(TileGemm, ReadsATransposedInPlace) { check_modes<float>(true); }

// The same bits whether the rows, columns and depth are computed at once or in pieces:
// rows one at a time, columns in two halves, the depth in two chained calls.
TEST(TileGemm, TheBitsDoNotDependOnHowTheWorkIsCut) {
  for (const Product& p : shapes()) {
    const std::vector<float> a = values<float>(p.m * p.depth, 4), b = values<float>(p.depth * p.n, 5);
    std::vector<float> whole(static_cast<std::size_t>(p.m * p.n)), pieces(whole.size(), 0.f);
    tile_gemm<float>(Into::overwrite, p.m, p.n, p.depth, {a.data(), p.depth, 1}, b.data(), p.n, whole.data(), p.n);
    const std::int64_t half = p.n / 2, cut = p.depth / 2;
    for (std::int64_t r = 0; r < p.m; ++r)
      for (auto [j0, j1] : {std::pair{std::int64_t{0}, half}, std::pair{half, p.n}}) {
        const StridedA<float> row{a.data() + r * p.depth, p.depth, 1};
        float* c = pieces.data() + r * p.n + j0;
        tile_gemm<float>(Into::chain, 1, j1 - j0, cut, row, b.data() + j0, p.n, c, p.n);
        tile_gemm<float>(Into::chain, 1, j1 - j0, p.depth - cut, row.depth_from(cut), b.data() + cut * p.n + j0, p.n, c, p.n);
      }
    for (std::size_t i = 0; i < whole.size(); ++i)
      ASSERT_EQ(whole[i], pieces[i]) << p.m << "x" << p.n << "x" << p.depth << " at " << i;
  }
}

TEST(TileGemm, ProductWithATransposedB) {
  for (const Product& p : shapes())
    for (bool accumulate : {false, true}) {
      const std::vector<double> a = values<double>(p.m * p.depth, 6), bt = values<double>(p.n * p.depth, 7),
                                c0 = values<double>(p.m * p.n, 8);
      std::vector<float> af(a.begin(), a.end()), btf(bt.begin(), bt.end()), c(c0.begin(), c0.end());
      tile_gemm_bt<float>(accumulate, p.m, p.n, p.depth, af.data(), p.depth, btf.data(), p.depth, c.data(), p.n);
      for (std::int64_t r = 0; r < p.m; ++r)
        for (std::int64_t j = 0; j < p.n; ++j) {
          double want = accumulate ? static_cast<float>(c0[r * p.n + j]) : 0.0, scale = 1;
          for (std::int64_t d = 0; d < p.depth; ++d) {
            want += static_cast<double>(af[r * p.depth + d]) * btf[j * p.depth + d];
            scale += std::fabs(static_cast<double>(af[r * p.depth + d]) * btf[j * p.depth + d]);
          }
          ASSERT_NEAR(c[r * p.n + j], want, 1e-6 * scale) << p.m << "x" << p.n << "x" << p.depth;
        }
    }
}

TEST(TileGemm, TransposedAProductOverALongDepthAtAnyThreadCount) {
  const std::int64_t m = 40, n = 70, depth = 1000;  // depth: several chunks of 128
  const std::vector<double> a = values<double>(depth * m, 9), b = values<double>(depth * n, 10);
  std::vector<float> af(a.begin(), a.end()), bf(b.begin(), b.end());
  std::vector<float> one(static_cast<std::size_t>(m * n)), two(one.size());
  const int threads = num_threads();
  set_num_threads(1);
  tile_gemm_at<float>(m, n, depth, af.data(), m, bf.data(), n, one.data(), n);
  set_num_threads(2);
  tile_gemm_at<float>(m, n, depth, af.data(), m, bf.data(), n, two.data(), n);
  set_num_threads(threads);
  for (std::int64_t r = 0; r < m; ++r)
    for (std::int64_t j = 0; j < n; ++j) {
      double want = 0, scale = 1;
      for (std::int64_t d = 0; d < depth; ++d) {
        want += static_cast<double>(af[d * m + r]) * bf[d * n + j];
        scale += std::fabs(static_cast<double>(af[d * m + r]) * bf[d * n + j]);
      }
      ASSERT_NEAR(one[r * n + j], want, 1e-6 * scale);
      ASSERT_EQ(one[r * n + j], two[r * n + j]) << "1 and 2 threads differ at " << r << ", " << j;
    }
}

}  // namespace
}  // namespace mograd
