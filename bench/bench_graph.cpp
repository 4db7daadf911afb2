// The cost of the graph itself: recording a tiny op and back-propagating through it.
//
// A chain of kOps ops on [4]-element tensors (alternately y * c and y + c, c a constant),
// so the arithmetic is negligible and what is timed is the framework: a Var, a Node and a
// pooled tensor per op, then the topological sort and one backward call per node.
//   graph     x requires grad; the chain, sum(y), backward
//   no_graph  the same chain and sum under NoGradGuard: values only
// graph − no_graph is what recording plus backward costs per op (main.cpp prints it).
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "bench/bench.h"

namespace bench {
namespace {

constexpr int kOps = 1000;

struct Chain {
  mograd::Var x{mograd::Tensor::from({0.5, -1.0, 2.0, 0.25}, {4}), true};
  // Close to 1 so that 500 multiplications neither overflow nor vanish.
  mograd::Var c{mograd::Tensor::from({1.001, 0.999, 1.0005, 0.9995}, {4})};

  mograd::Var forward() const {
    mograd::Var y = x;
    for (int i = 0; i < kOps; ++i) y = (i % 2 == 0) ? y * c : y + c;
    return y;
  }
  mograd::Var with_graph() {
    x.zero_grad();
    mograd::Var y = forward();
    mograd::backward(mograd::sum(y));
    return y;
  }
  mograd::Var without_graph() const {
    mograd::NoGradGuard no_grad;
    mograd::Var y = forward();
    benchmark::DoNotOptimize(mograd::sum(y));
    return y;
  }
};

// Both variants give the same values, and dy/dx = c^(kOps/2) elementwise (the additions
// do not change the slope), which checks the backward without a second implementation.
void validate(const std::string& key, Chain& chain) {
  mograd::Var plain = chain.without_graph(), recorded = chain.with_graph();
  expect_close(key, "y with the graph", values(recorded.value()), values(plain.value()), 0.0);
  std::vector<float> slope;
  for (double c : chain.c.value().to_vector()) slope.push_back(static_cast<float>(std::pow(c, kOps / 2)));
  expect_close(key, "dy/dx", values(chain.x.grad().value()), slope, 1e-4);
}

template <class Body> void run(benchmark::State& state, Body body) {
  use_threads(state);
  Chain chain;
  const std::string key = fmt::format("autograd/chain{}", kOps);
  validate_once(key, [&] { validate(key, chain); });
  for (auto _ : state) benchmark::DoNotOptimize(body(chain));
  state.counters["ops"] = rate(kOps);
  // Inverted rate: seconds per op, which the console prints as e.g. "250ns".
  state.counters["per_op"] =
      benchmark::Counter(kOps, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

}  // namespace

void register_graph() {
  Variant plain{"no_graph", [](benchmark::State& s) { run(s, [](Chain& c) { return c.without_graph(); }); }};
  Variant recorded{"graph", [](benchmark::State& s) { run(s, [](Chain& c) { return c.with_graph(); }); }};
  // Single-threaded: [4]-element ops never reach the parallel grain anyway.
  add_twins("autograd", fmt::format("chain{}x4", kOps), plain, recorded, {1});
}

}  // namespace bench
