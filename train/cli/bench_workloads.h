#pragma once
// The workloads `mograd bench` times (bench_command.h), each built once with the thesis's
// shapes and untrained weights (the time does not depend on their values):
//   cleaner        ch. 4 training step: forward through the loop, L_MSE + L_der + L_dis,
//                  backward, clip, Adam (34 channels, `layers` × LSTM 128; batch 32, 64 frames)
//                  (cleaner, stream, inpaint and inpaint-infer build GRU layers instead with
//                  WorkloadSize::cell, `mograd bench --cell gru`)
//   regressor      ch. 5 stage 1 step: U-Net 32/64/128 from the lower face's controls to its
//                  blendshapes, MSE, backward, Adam (batch 128, 64 frames)
//   autoencoder    ch. 5 stage 2 step: the frozen regressor (BatchNorm statistics updating),
//                  then the U-Net autoencoder, MSE, backward, Adam (batch 128, 64 frames)
//   inpaint        ch. 6 training iteration (inpaint_iteration): D step with the WGAN-GP
//                  double-backward penalty, then G step (BiLSTM `layers` × 128; batch 32,
//                  200 frames, no guidance, masks drawn as in training)
//   lstm, gru,     `layers` (default 1) LSTM or GRU layers `width` → `width` (default 128), or
//   conv1d         Conv1D `width` → `width` kernel `kernel` (default 3, padded to keep the
//                  length), forward + backward (batch 32, 64 frames)
//   stream         the cleaner live at batch 1 (CleanerStream, float32 or bf16 weights, each
//                  frame split over the threads); a repeat streams 1000 frames
//   edit-infer     `mograd edit`'s networks: the three face groups' regressor + autoencoder
//                  over one 202-frame take (EditingSystem::animate)
//   inpaint-infer  `mograd inpaint`'s generator filling frames 50–150 of a 200-frame take
//                  (inpaint_take)
//   gemm           one float32 [n × n] · [n × n] product through mograd's matmul (Eigen),
//                  n = --frames (default 1024): the machine's GEMM peak the others are read
//                  against (bench/bench_gemm.cpp measures it beside the BLAS libraries)
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "layers/recurrent_cell.h"
#include "tensor/packed_gemv.h"
#include "tensor/random.h"

namespace mograd {

// The sizes a workload is built with (0 = its default), and the format of stream's weights.
struct WorkloadSize {
  std::int64_t batch = 0, frames = 0, layers = 0;
  std::int64_t width = 0, kernel = 0;  // lstm, gru: hidden size; conv1d: channels and kernel
  WeightFormat weights = WeightFormat::f32;
  RecurrentCellKind cell = RecurrentCellKind::lstm;  // cleaner, stream, inpaint, inpaint-infer
};

struct Workload {
  std::function<void()> step;  // one timed repeat
  std::int64_t batch = 0, frames = 0, layers = 0;  // as built, defaults resolved (layers 0: none)
  RecurrentCellKind cell = RecurrentCellKind::lstm;  // of the layers, when there are some
  std::int64_t width = 0, kernel = 0;              // lstm, gru, conv1d: as built (0: not a size of it)
  double frames_per_step = 0;  // frames one repeat processes
  double units_per_step = 1;   // what median_s is per: 1 (a repeat) or, for stream, its frames
  std::int64_t params = 0;     // parameters of the networks the step runs (trained or frozen)
  double flops = 0;            // per unit of median_s (bench_flops.h)
};

const std::vector<std::string>& workload_names();
// The sizes `name` is built with, defaults filled in (0 stays 0 where a size is not one of
// the workload's); throws a clear error for a size the workload does not take (--batch on
// stream, say), before anything is built or timed.
WorkloadSize resolve_workload_size(const std::string& name, const WorkloadSize& size);
Workload make_workload(const std::string& name, const WorkloadSize& size, Generator& gen);

}  // namespace mograd
