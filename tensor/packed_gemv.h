#pragma once
// A weight matrix packed once for products with one row at a time: y = x·W, x [K], W [K, N].
// This is inference at batch 1 (the streamed cleaner), where each product reads every
// weight once and does 2 FLOPs with it, so its time is the time to stream W from cache:
// the layout is chosen for that stream, not for reuse.
//
// Layout: the columns are cut into panels of up to 16 SIMD packets (8 with AVX2's 16
// registers: the panel's accumulators take half the register file), and each panel is
// stored on its own, row after row, so a product walks one contiguous block per panel
// (W row-major would read 1 KB, skip the rest of the row, and so on). Each output is one
// FMA chain over k = 0..K−1 in order whatever the panel, so the bits do not depend on N.
//
// Formats:
//   f32   the weights as they are.
//   bf16  bfloat16 weights (round to nearest even), half the bytes to stream. The rows are
//         interleaved in pairs (k = 2q, 2q+1 side by side per column) for AVX512_BF16's
//         dot-product instruction, which multiplies bf16 pairs and accumulates in float32;
//         x is rounded to bf16 the same way, products and sums stay float32. Without that
//         instruction (AVX-512F, AVX2, SSE2 builds) the pairs are widened to float32 on
//         load (a shift and a mask: bf16 is the high half of a float32) and multiplied with
//         FMAs, still reading half the bytes; its sums may differ from the dot-product
//         instruction's in the last bit.
#include <cstdint>
#include <string>
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

enum class WeightFormat { f32, bf16 };
const char* weight_format_name(WeightFormat f);  // "f32", "bf16"
// How this build multiplies bf16 weights: "AVX512_BF16 dot products" or "widened on load".
const char* bf16_kernel_path();

// float32 → bfloat16 bits, rounded to nearest even (NaN stays NaN); and back, exactly.
std::uint16_t to_bf16(float v);
float from_bf16(std::uint16_t b);

class PackedMatrix {
 public:
  PackedMatrix() = default;
  // W is a [K, N] float32 tensor.
  PackedMatrix(const Tensor& w, WeightFormat format);

  // y[0..N) = x·W, or y += x·W with `accumulate`; x holds K values. Uses a scratch buffer
  // of the object: one product at a time per PackedMatrix.
  void multiply(const float* x, float* y, bool accumulate = false) const;

  std::int64_t rows() const { return K_; }
  std::int64_t cols() const { return N_; }
  WeightFormat format() const { return format_; }
  std::int64_t bytes() const;  // what one product streams

 private:
  struct Panel {
    std::int64_t col0, packets, offset;  // first column, width in packets, start in the buffer
  };
  WeightFormat format_ = WeightFormat::f32;
  std::int64_t K_ = 0, N_ = 0;
  std::vector<Panel> panels_;
  Tensor f32_;                            // f32 panels
  std::vector<std::uint16_t> bf16_;       // bf16 panels, rows in pairs (K rounded up to even)
  mutable std::vector<std::uint32_t> x_pairs_;  // x as bf16 pairs, per product
  mutable Tensor out_;                    // the panels' outputs, N rounded up to packets
};

}  // namespace mograd
