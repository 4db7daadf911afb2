// The ch. 4 cleaner live: one streamed frame at batch 1 (thesis shapes: 34 channels, 2 LSTM
// layers of 128, K = 1). The reference is the same frame through the autograd ops
// (Cleaner::step without a graph, fused cells), which is how frames were streamed before
// the packed engine; mograd is CleanerStream, with float32 and with bf16 weights.
#include <fmt/format.h>

#include <vector>

#include "autograd/engine.h"
#include "bench/bench.h"
#include "train/face/rig.h"
#include "train/models/cleaner_stream.h"

namespace bench {
namespace {

struct Model {
  mograd::Generator gen{7};
  mograd::Cleaner cleaner{mograd::CleanerConfig{.channels = mograd::standard_rig().channel_names()}, gen};
  Model() {
    // Non-zero output weights, as after training (they start at zero).
    for (auto& [name, p] : cleaner.named_parameters()) {
      mograd::Tensor t = p.value();
      float* v = t.data<float>();
      for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform(-0.05, 0.05));
    }
    cleaner.eval();
  }
};

// The frame a step feeds: a slowly changing pose.
void next_frame(std::vector<float>& frame, int n) { frame[n % frame.size()] = 0.2f + 0.01f * static_cast<float>(n % 7); }

// Cleaner::step on Vars, state kept between frames.
struct GraphStream {
  explicit GraphStream(Model& model) : m(model) {}
  Model& m;
  mograd::CleanerState state;
  mograd::Tensor dt = mograd::Tensor::full({1, 1}, 1.0 / 60.0);
  bool started = false;
  std::span<const float> step(const std::vector<float>& frame) {
    mograd::NoGradGuard no_grad;
    mograd::Tensor x = mograd::Tensor::empty({1, static_cast<std::int64_t>(frame.size())});
    std::copy(frame.begin(), frame.end(), x.data<float>());
    if (!started) {
      state = m.cleaner.initial_state(mograd::Var(x));
      started = true;
    } else {
      m.cleaner.step(state, mograd::Var(x), mograd::Var(dt));
    }
    const mograd::Tensor& e = state.estimate.value();
    return {e.data<float>(), static_cast<std::size_t>(e.numel())};
  }
};

void run(benchmark::State& state, bool packed, mograd::WeightFormat format) {
  const int threads = use_threads(state);
  Model m;
  std::vector<float> frame(static_cast<std::size_t>(m.cleaner.config().num_channels()), 0.2f);
  const std::string key = fmt::format("stream/cleaner_34x2x128/{}/threads:{}", weight_format_name(format), threads);
  validate_once(key, [&] {
    GraphStream graph(m);
    mograd::CleanerStream stream(m.cleaner, format);
    std::vector<float> f(frame), got, want;
    for (int n = 0; n < 100; ++n) {
      next_frame(f, n);
      auto a = stream.step(f, 1.0 / 60.0);
      got.assign(a.begin(), a.end());
      auto b = graph.step(f);
      want.assign(b.begin(), b.end());
    }
    expect_close(key, "frame 100", got, want, format == mograd::WeightFormat::f32 ? 1e-5 : 1e-2);
  });
  GraphStream graph(m);
  mograd::CleanerStream stream(m.cleaner, format);
  auto step = [&](int n) {
    next_frame(frame, n);
    return packed ? stream.step(frame, 1.0 / 60.0) : graph.step(frame);
  };
  int n = 0;
  for (int i = 0; i < 100; ++i) step(n++);  // past the first frame, pool warm
  for (auto _ : state) benchmark::DoNotOptimize(step(n++).data());
  state.counters["frames"] = rate(1.0);
}

}  // namespace

void register_stream() {
  using mograd::WeightFormat;
  Variant reference{"reference", [](benchmark::State& s) { run(s, false, WeightFormat::f32); }};
  add_twins("stream", "cleaner_34x2x128", reference,
            {"mograd", [](benchmark::State& s) { run(s, true, WeightFormat::f32); }}, {1});
  add_twins("stream", "cleaner_34x2x128_bf16", reference,
            {"mograd", [](benchmark::State& s) { run(s, true, WeightFormat::bf16); }}, {1});
}

}  // namespace bench
