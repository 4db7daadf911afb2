#pragma once
// FLOP counts of `mograd bench`'s workloads, from their shapes alone, so that a measured time
// becomes an achieved GFLOP/s comparable with the machine's GEMM peak (`mograd bench gemm`).
//
// Counted: the GEMM-like products (matmul, the LSTM gates' two products, Conv1D), 2 FLOPs per
// multiply-add. Left out: elementwise work (gates, activations, BatchNorm, Adam), a few
// percent of the FLOPs and bound by memory rather than by the multipliers.
//
// Training: forward + backward ≈ 3 × forward. Each forward product y = x·W has two products
// of its size in the backward pass, ∂x = ∂y·Wᵀ and ∂W = xᵀ·∂y (a layer whose input needs no
// gradient skips the first, so this slightly over-counts the first layer). The GAN's count
// and its double backward are derived at inpaint_iteration_flops.
#include <cstdint>

#include "layers/unet.h"
#include "train/models/cleaner.h"
#include "train/models/inpaint_gan.h"

namespace mograd {

inline constexpr double kBackwardFactor = 3.0;  // forward + backward, in forward products

// One LSTM direction over `rows` = batch × steps rows: x·W_ih [in, 4H] and h·W_hh [H, 4H].
double lstm_flops(double rows, std::int64_t in, std::int64_t hidden);
// One GRU direction: x·W_ih [in, 3H] and h·W_hh [H, 3H].
double gru_flops(double rows, std::int64_t in, std::int64_t hidden);
// Conv1D over `batch` sequences of `out_frames` output frames: [Cin·K] · [Cin·K, Cout] a frame.
double conv1d_flops(double batch, std::int64_t out_frames, std::int64_t in, std::int64_t out, std::int64_t kernel);

// Forward passes.
//   cleaner: T − 1 loop steps of the stacked cells, the first cell's residual projection and
//            the dense output, batch B
double cleaner_forward_flops(const CleanerConfig& c, std::int64_t batch, std::int64_t frames);
//   U-Net: every block's Conv1D at its level's length T / 2^l, and the head
double unet_forward_flops(std::int64_t in, std::int64_t out, const UNetOptions& o, std::int64_t batch,
                          std::int64_t frames);
//   generator: both directions of every BiLSTM layer, and the dense output
double generator_forward_flops(const InpaintConfig& c, std::int64_t batch, std::int64_t frames);
//   critic: Y = X ⊕ D(X) (counted as its channel GEMM), the four strided convolutions, the linear score
double critic_forward_flops(const InpaintConfig& c, std::int64_t batch);

// One GAN iteration (inpaint_iteration): 4 generator forwards' worth and 15 critic ones.
double inpaint_iteration_flops(const InpaintConfig& c, std::int64_t batch);

}  // namespace mograd
