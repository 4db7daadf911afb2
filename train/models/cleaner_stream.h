#pragma once
// The cleaner live: one frame in, one cleaned frame out, causal and in constant memory
// (the state is the estimate, its derivatives and the LSTM cells — nothing grows with the
// length of the stream). The computation of Cleaner::step at batch 1 without the autograd
// graph: Cleaner::clean runs its frames through here, so a file and a stream give the same
// numbers, and Cleaner::forward (training) agrees to float rounding (tested).
//
// Why its own engine: at batch 1 a frame is ~400 000 multiply-adds that read each weight
// once, so its time is the time to stream the weights from cache plus whatever else runs.
// Through the general ops a frame made ~60 tensors and nodes (a third of its time); here
// the weights are packed once (tensor/packed_gemv.h: each cell's W_ih and W_hh stacked into
// one matrix, read as one contiguous stream) and a frame allocates nothing.
//
// bf16 weights (WeightFormat::bf16) halve the bytes streamed; the features, the state and
// every sum stay float32. README gives its speed and its test-set error beside float32's.
#include <cstdint>
#include <span>
#include <vector>

#include "tensor/packed_gemv.h"
#include "train/models/cleaner.h"

namespace mograd {

class CleanerStream {
 public:
  // A snapshot of `model`'s weights and statistics: training the model later does not
  // change the stream.
  explicit CleanerStream(Cleaner& model, WeightFormat format = WeightFormat::f32);

  // The cleaned frame for `frame` (the model's channels, in its order). `dt` is the time
  // since the previous frame in seconds (finite, > 0); it is ignored on the first frame,
  // which is returned as it is (the estimate starts at the first capture). The returned
  // span stays valid until the next call.
  std::span<const float> step(std::span<const float> frame, double dt);
  // Forgets the past: the next frame starts a new take.
  void reset();
  std::int64_t frames() const { return frames_; }
  // The bytes of weights one frame reads.
  std::int64_t weight_bytes() const;

 private:
  struct Layer {
    PackedMatrix w;              // [in + H, 4H]: W_ih over W_hh, multiplied by [x | h]
    std::vector<float> bias;     // b_ih + b_hh
    std::vector<float> xh, a;    // [x | h] and the gates, reused every frame
    std::vector<float> h, c, tanh_c;
    bool residual;               // in == H: the cell's input is added to its output
  };
  void first_frame(std::span<const float> frame);

  CleanerConfig config_;
  std::vector<Layer> layers_;
  PackedMatrix out_w_;
  std::vector<float> out_bias_, out_scale_, mean_, inv_std_;
  // The loop's state: x̂[n], x̂^(1..K)[n−1] and u^(0..K−1)[n], each K·M or M, k-major.
  std::vector<float> estimate_, estimate_derivs_, input_levels_;
  std::vector<float> u_, features_, d_;  // per frame scratch: u^(0..K), the features, x̂^(1..K)
  std::int64_t frames_ = 0;
};

}  // namespace mograd
