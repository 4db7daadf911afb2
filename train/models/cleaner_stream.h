#pragma once
// The cleaner live: one frame in, one cleaned frame out, causal and in constant memory
// (the state is the estimate, its derivatives and the recurrent cells — nothing grows with the
// length of the stream). The computation of Cleaner::step at batch 1 without the autograd
// graph: Cleaner::clean runs its frames through here, so a file and a stream give the same
// numbers, and Cleaner::forward (training) agrees to float rounding (tested).
//
// Why its own engine: at batch 1 a frame is ~400 000 multiply-adds that read each weight
// once, so its time is the time to stream the weights from cache plus whatever else runs.
// Through the general ops a frame made ~60 tensors and nodes (a third of its time); here
// the weights are packed once (tensor/packed_gemv.h: an LSTM cell's W_ih and W_hh stacked
// into one matrix, read as one contiguous stream; a GRU cell's two apart, since its reset gate
// multiplies h·W_hn alone) and a frame allocates nothing.
//
// bf16 weights (WeightFormat::bf16) halve the bytes streamed; the features, the state and
// every sum stay float32. docs/benchmarking.md says how its speed and its test-set error beside float32's are measured.
//
// Slices: each cell's units can be cut into slices, each with its own packed columns (the
// gates of its units) and run by its own thread, so that two cores each stream half of
// the weights from their own cache; the threads meet once per layer. Every output is the
// same FMA chain however the units are cut, so the numbers do not depend on the slices.
#include <cstdint>
#include <span>
#include <vector>

#include "tensor/packed_gemv.h"
#include "train/models/cleaner.h"

namespace mograd {

class CleanerStream {
 public:
  // A snapshot of `model`'s weights and statistics: training the model later does not
  // change the stream. `slices`: threads a frame is split over (at most one per 16 units).
  // One by default: two threads are faster on an idle machine, but each frame then waits
  // for the second core at every layer, which a busy machine makes far slower (docs/benchmarking.md).
  explicit CleanerStream(Cleaner& model, WeightFormat format = WeightFormat::f32, int slices = 1);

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
  // One slice of a cell: units [u0, u1) and their gates' columns (n = u1 − u0).
  //   LSTM  w = [W_ih; W_hh] [in + H, 4n], multiplied by [x | h]; bias b_ih + b_hh
  //   GRU   w = W_ih [in, 3n] and w_hh = W_hh [H, 3n]; bias b_ih, bias_hh b_hh
  struct Slice {
    std::int64_t u0, u1;
    PackedMatrix w, w_hh;
    PackedMatrix projection;   // [in, n], the first cell's residual (when it has one)
    std::vector<float> bias, bias_hh;
    std::vector<float> xh, a, gh, tanh_c, projected;  // per frame scratch
  };
  struct Layer {
    std::int64_t in;           // the cell's input size
    bool residual;             // in == H: the cell's input is added to its output
    bool projected;            // the input's projection is added to the output instead
    std::vector<Slice> slices;
    std::vector<float> h[2];   // h of the previous frame and of this one (by frame parity):
                               // a slice reads all of the old while others write the new
    std::vector<float> c, out; // the LSTM's cell (each slice updates its units), h' + x (or + P x)
  };
  // Slice `sl` of one cell: h_old (the whole previous h) -> its units of h_new.
  static void lstm_slice(Layer& l, Slice& sl, const float* x, const float* h_old, float* h_new);
  static void gru_slice(Slice& sl, const float* x, const float* h_old, float* h_new);
  void first_frame(std::span<const float> frame);
  void features(std::span<const float> frame, float dt);
  // Slice `s` of every cell in turn, on the features; `parity` picks this frame's h.
  // With several slices, called by one thread each inside a parallel region (one barrier
  // per layer).
  void run_slice(std::size_t s, int parity);
  // The last layer's output after run_slice.
  const float* network_output(int parity) const;

  CleanerConfig config_;
  std::size_t slices_ = 1;
  std::vector<Layer> layers_;
  PackedMatrix out_w_;
  std::vector<float> out_bias_, out_scale_, mean_, inv_std_;
  // The loop's state: x̂[n], x̂^(1..K)[n−1] and u^(0..K−1)[n], each K·M or M, k-major.
  std::vector<float> estimate_, estimate_derivs_, input_levels_;
  std::vector<float> u_, features_, d_;  // per frame scratch: u^(0..K), the features, x̂^(1..K)
  std::int64_t frames_ = 0;
};

}  // namespace mograd
