// `mograd edit` end to end on the thesis's interactive case (ch. 5.3.4: "less than 0.015 s
// for a typical scene of 8 seconds (202 frames) on CPU"): measure the take's control
// curves, apply an edit expression, run the three face groups' regressor + autoencoder over
// the whole take. File I/O is left out, as in the thesis's interactive tool.
//
// The weights are an untrained model's (the time does not depend on their values), the
// architecture the default of `mograd train regressor`, the take a simulated 202-frame
// speech sequence at 25 fps. Its own executable (mograd_bench_edit): it has no reference
// twin for mograd_bench's ratio table.
#include <benchmark/benchmark.h>

#include "tensor/parallel.h"
#include "train/cli/edit_command.h"
#include "train/face/simulator.h"

namespace {

struct Fixture {
  std::unique_ptr<mograd::EditingSystem> model;
  mograd::Tensor take;  // [202, 34]
};

const Fixture& fixture() {
  static const Fixture f = [] {
    const mograd::Rig rig = mograd::standard_rig();
    mograd::synth::SequenceSpec spec;
    spec.id = "take";
    spec.sentences = 3;
    spec.noisy = false;
    mograd::Generator gen(7);
    mograd::Sequence s = mograd::synth::simulate_sequence(rig, mograd::synth::sample_subject_style(gen), spec, 11);
    if (s.frames() < 202) std::abort();  // three sentences last longer than 8 s
    s.clean = s.clean.narrow_rows(0, 202).clone();
    Fixture out{std::make_unique<mograd::EditingSystem>(mograd::make_editing_layout(rig, {s}), mograd::EditingConfig{}, gen), s.clean};
    return out;
  }();
  return f;
}

void BM_Edit202Frames(benchmark::State& state) {
  mograd::set_num_threads(static_cast<int>(state.range(0)));
  const Fixture& f = fixture();
  for (auto _ : state) {
    mograd::Tensor out = mograd::edit_take(*f.model, f.take, "mouth_corners*1.3@40:120", mograd::EditingMethod::ours);
    benchmark::DoNotOptimize(out.data<float>());
  }
  state.counters["frames"] = benchmark::Counter(202.0, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_Edit202Frames)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
