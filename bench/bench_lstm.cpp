// LSTM layer, forward + backward, float32: the fused layer (one node over all steps,
// layers/lstm_kernels.h) against the composite path (a loop of composite cells built from
// autograd ops, the input projection still hoisted), so the ratio shows what fusing buys.
//
// One layer, batch 32, 64 steps, 128 inputs, 128 hidden. An iteration is a training step's
// share of the layer: forward from zero state, backward with a fixed output gradient into
// the input and all four parameters (dx included: a stacked layer needs it), gradients
// cleared first. Throughput is frames (B·T) per second.
#include <fmt/format.h>

#include "autograd/engine.h"
#include "bench/bench.h"
#include "layers/lstm.h"
#include "tensor/random.h"

namespace bench {
namespace {

struct Dims {
  std::int64_t batch, steps, in, hidden;
  std::string name() const { return fmt::format("b{}_t{}_c{}_h{}", batch, steps, in, hidden); }
};

// The layer, its input and the output gradient, identical for both variants (same seed).
struct Problem {
  mograd::Generator gen{42};
  mograd::LSTM lstm;
  mograd::Var x;
  mograd::Var grad_y;
  Problem(const Dims& d, mograd::RecurrentImpl impl)
      : lstm(d.in, d.hidden, gen, {.impl = impl}),
        x(mograd::rand_uniform({d.batch, d.steps, d.in}, -1.0, 1.0, gen), true),
        grad_y(mograd::rand_uniform({d.batch, d.steps, d.hidden}, -1.0, 1.0, gen)) {}

  void step() {
    lstm.zero_grad();
    x.zero_grad();
    mograd::backward(lstm(x), grad_y);
  }
  // The output and every gradient, for validation.
  std::vector<mograd::Tensor> results() {
    mograd::Tensor y = lstm(x).value();
    step();
    std::vector<mograd::Tensor> r{y, x.grad().value()};
    for (const mograd::Var& p : lstm.parameters()) r.push_back(p.grad().value());
    return r;
  }
};

void run(benchmark::State& state, const Dims& d, mograd::RecurrentImpl impl) {
  const int threads = use_threads(state);
  const std::string key = fmt::format("lstm/{}/threads:{}", d.name(), threads);
  validate_once(key, [&] {
    Problem fused(d, mograd::RecurrentImpl::fused), composite(d, mograd::RecurrentImpl::composite);
    std::vector<mograd::Tensor> got = fused.results(), want = composite.results();
    const char* what[] = {"output", "dx", "dw_ih", "dw_hh", "db_ih", "db_hh"};
    for (std::size_t i = 0; i < got.size(); ++i) expect_close(key, what[i], values(got[i]), values(want[i]), 1e-4);
  });
  Problem p(d, impl);
  p.step();  // warm the storage pool
  for (auto _ : state) p.step();
  state.counters["frames"] = rate(static_cast<double>(d.batch * d.steps));
}

}  // namespace

void register_lstm() {
  for (Dims d : {Dims{32, 64, 128, 128}}) {
    Variant reference{"reference", [d](benchmark::State& s) { run(s, d, mograd::RecurrentImpl::composite); }};
    Variant fused{"mograd", [d](benchmark::State& s) { run(s, d, mograd::RecurrentImpl::fused); }};
    add_twins("lstm", d.name(), reference, fused);
  }
}

}  // namespace bench
