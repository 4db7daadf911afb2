// The ch. 4 cleaner live: one streamed frame at batch 1 (thesis shapes: 34 channels, 2 LSTM
// layers of 128, K = 1), fused cells against the same model on composite autograd cells.
// The bar is under 50 µs a frame on one core.
#include <fmt/format.h>

#include <vector>

#include "bench/bench.h"
#include "train/face/rig.h"
#include "train/models/cleaner_stream.h"

namespace bench {
namespace {

struct StreamProblem {
  mograd::Generator gen{7};
  mograd::Cleaner model;
  mograd::CleanerStream stream{model};
  std::vector<float> frame;
  explicit StreamProblem(mograd::LSTMImpl impl)
      : model(mograd::CleanerConfig{.channels = mograd::standard_rig().channel_names()}, gen),
        frame(static_cast<std::size_t>(model.config().num_channels()), 0.2f) {
    // Non-zero output weights, as after training (they start at zero).
    for (auto& [name, p] : model.named_parameters()) {
      mograd::Tensor t = p.value();
      float* v = t.data<float>();
      for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform(-0.05, 0.05));
    }
    model.set_cell_impl(impl);
  }
  std::span<const float> step(int n) {
    frame[n % frame.size()] = 0.2f + 0.01f * static_cast<float>(n % 7);
    return stream.step(frame, 1.0 / 60.0);
  }
};

void run(benchmark::State& state, mograd::LSTMImpl impl) {
  const int threads = use_threads(state);
  const std::string key = fmt::format("stream/cleaner_34x2x128/threads:{}", threads);
  validate_once(key, [&] {
    StreamProblem fused(mograd::LSTMImpl::fused), composite(mograd::LSTMImpl::composite);
    std::vector<float> got, want;
    for (int n = 0; n < 100; ++n) {
      auto a = fused.step(n);
      got.assign(a.begin(), a.end());
      auto b = composite.step(n);
      want.assign(b.begin(), b.end());
    }
    expect_close(key, "frame 100", got, want, 1e-4);
  });
  StreamProblem p(impl);
  int n = 0;
  for (int i = 0; i < 100; ++i) p.step(n++);  // past the first frame, pool warm
  for (auto _ : state) benchmark::DoNotOptimize(p.step(n++).data());
  state.counters["frames"] = rate(1.0);
}

}  // namespace

void register_stream() {
  Variant reference{"reference", [](benchmark::State& s) { run(s, mograd::LSTMImpl::composite); }};
  Variant fused{"mograd", [](benchmark::State& s) { run(s, mograd::LSTMImpl::fused); }};
  add_twins("stream", "cleaner_34x2x128", reference, fused, {1});
}

}  // namespace bench
