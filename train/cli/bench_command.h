#pragma once
// `mograd bench`: one training step of a thesis model (or a layer's forward + backward, or
// one streamed frame) with the thesis's shapes, timed after a warm-up as the median of
// repeats. What users benchmark with; bench/ builds its comparisons on the same shapes.
//   cleaner      ch. 4: forward through the loop, L_MSE + L_der + L_dis, backward, clip, Adam
//                (34 channels, 2 × LSTM 128; default batch 32, 64 frames)
//   regressor    ch. 5 stage 1: U-Net 32/64/128 from the lower face's controls to its
//                blendshapes, MSE, backward, Adam (default batch 128, 64 frames)
//   autoencoder  ch. 5 stage 2: the frozen regressor (BatchNorm statistics updating), then
//                the U-Net autoencoder, MSE, backward, Adam (default batch 128, 64 frames)
//   lstm         one LSTM layer 128 → 128, forward + backward (default batch 32, 64 frames)
//   conv1d       one Conv1D 128 → 128, k 3, forward + backward (default batch 32, 64 frames)
//   stream       the cleaner on one frame at batch 1 (a repeat streams 1000 frames)
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace mograd {

struct BenchArgs {
  std::string what;
  std::int64_t batch = 0, frames = 0;  // 0: the model's default
  int repeats = 20, warmup = 3;
  bool json = false;
};

void add_bench_command(CLI::App& app, BenchArgs& args);
int run_bench(const BenchArgs& args);

}  // namespace mograd
