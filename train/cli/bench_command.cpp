#include "train/cli/bench_command.h"

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <vector>

#include "tensor/parallel.h"
#include "train/cli/bench_workloads.h"
#include "train/cli/json.h"
#include "train/loop/progress.h"

namespace mograd {

void add_bench_command(CLI::App& app, BenchArgs& a) {
  CLI::App* cmd = app.add_subcommand("bench", "Time one training step of a model (or a layer, an inference, a GEMM)");
  cmd->add_option("what", a.what,
                  "Training steps: cleaner, regressor, autoencoder, inpaint; layers: lstm, conv1d; inference: stream, "
                  "edit-infer, inpaint-infer; the GEMM peak: gemm")
      ->required()
      ->check(CLI::IsMember(workload_names()));
  cmd->add_option("--batch", a.batch, "Batch size (default 32; regressor and autoencoder 128)")->check(CLI::PositiveNumber);
  cmd->add_option("--frames", a.frames,
                  "Frames per window (default 64; inpaint 200; edit-infer 202, inpaint-infer 200: the take; "
                  "gemm: the matrices' side, 1024)")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--layers", a.layers, "LSTM layers of cleaner, stream, inpaint, inpaint-infer (default 2)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--threads", a.threads, "Worker threads (default: as `mograd --threads`, MOGRAD_THREADS, all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--repeats", a.repeats, "Timed repeats (default 20); the median is reported")->check(CLI::Range(1, 100000));
  cmd->add_option("--warmup", a.warmup, "Untimed repeats first (default 3)")->check(CLI::Range(0, 100000));
  cmd->add_flag("--bf16", a.bf16, "stream: bf16 weights (mograd clean --bf16)");
  cmd->add_flag("--json", a.json,
                "One JSON object: name, threads, batch, frames, median_s, frames_per_s, params, flops, gflops_per_s");
}

int run_bench(const BenchArgs& a) {
  if (a.threads > 0) set_num_threads(a.threads);
  Generator gen(1);  // also the dropout generator of the models: it outlives the workload
  const WeightFormat weights = a.bf16 ? WeightFormat::bf16 : WeightFormat::f32;
  Workload w = make_workload(a.what, {.batch = a.batch, .frames = a.frames, .layers = a.layers, .weights = weights}, gen);
  for (int i = 0; i < a.warmup; ++i) w.step();
  std::vector<double> seconds;
  for (int i = 0; i < a.repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    w.step();
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(seconds.begin(), seconds.begin() + seconds.size() / 2, seconds.end());
  const double median = seconds[seconds.size() / 2];
  const double per_unit = median / w.units_per_step;  // stream: per frame
  const double fps = w.frames_per_step / median, gflops = w.flops / per_unit * 1e-9;
  const bool per_frame = w.units_per_step > 1;
  if (a.json) {
    JsonLine row;
    row.field("name", a.what)
        .field("threads", num_threads())
        .field("batch", static_cast<long long>(w.batch))
        .field("frames", static_cast<long long>(w.frames))
        .field("median_s", per_unit)
        .field("frames_per_s", fps)
        .field("params", static_cast<long long>(w.params))
        .field("flops", w.flops)
        .field("gflops_per_s", gflops);
    if (w.layers > 0) row.field("layers", static_cast<long long>(w.layers));
    if (a.what == "stream") row.field("weights", weight_format_name(weights));
    fmt::print("{}\n", row.str());
  } else {
    const std::string shape = per_frame ? "one frame at batch 1" : fmt::format("batch {}, {} frames", w.batch, w.frames);
    const std::string layers = (w.layers > 0 ? fmt::format(", {} LSTM layers", w.layers) : "") +
                               (a.what == "stream" ? fmt::format(", {} weights", weight_format_name(weights)) : "");
    fmt::print("{}: {}{}, {} thread{}: median {:.4g} ms {} ({} frames/s, {:.1f} GFLOP/s) over {} repeats\n", a.what,
               shape, layers, num_threads(), num_threads() == 1 ? "" : "s", per_unit * 1e3,
               per_frame ? "per frame" : "per step", format_rate(fps), gflops, a.repeats);
  }
  return 0;
}

}  // namespace mograd
