#include "train/models/inpaint_training_chunks.h"

#include <array>
#include <functional>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "tensor/error.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

// A shared_ptr that does not own: the model's networks live in the caller's scope.
template <class T> std::shared_ptr<T> borrowed(T& t) { return std::shared_ptr<T>(&t, [](T*) {}); }

int checked_chunks(int chunks) {
  if (chunks < 1) fail("[train inpaint] {} chunks: at least 1 is needed", chunks);
  return chunks;
}

std::vector<std::shared_ptr<InpaintPair>> make_replicas(const InpaintConfig& config, std::vector<Generator>& draws) {
  std::vector<std::shared_ptr<InpaintPair>> out;
  for (Generator& g : draws)  // their initial weights are overwritten before every step
    out.push_back(std::make_shared<InpaintPair>(std::make_shared<InpaintGenerator>(config, g),
                                                std::make_shared<InpaintDiscriminator>(config, g)));
  return out;
}

std::vector<std::shared_ptr<Module>> as_modules(const std::vector<std::shared_ptr<InpaintPair>>& replicas) {
  return {replicas.begin(), replicas.end()};
}

Tensor rows_of(const Tensor& t, const ChunkRange& r) { return t.defined() ? slice(t, 0, r.begin, r.end) : Tensor(); }

// The chunks' numbers (each already weighed by its share), summed in chunk order; empty
// chunks (fewer rows than chunks) returned none.
std::vector<double> summed(const std::vector<DataParallel::Results>& parts, std::size_t n) {
  std::vector<double> sum(n, 0.0);
  for (const DataParallel::Results& p : parts)
    for (std::size_t k = 0; k < p.size() && k < n; ++k) sum[k] += p[k];
  return sum;
}

Var scalar_var(double v) { return Var(Tensor::scalar(v, Dtype::f64)); }

// A chunk's loss for backward and its terms (unweighted; the D step's three, the G step's
// four), from its replica, the critic's forward pass on that replica, its rows of the inputs
// and truth, and its draws.
struct ChunkLoss {
  Var total;
  std::array<double, 4> terms;
};
using ChunkLossOf =
    std::function<ChunkLoss(InpaintPair& replica, const Critic& critic, const InpaintInputs& in, const Tensor& truth,
                            Generator& draws)>;

// One of the two steps' backward over the chunks: the total and the terms, each
// chunk's weighed by its share of the rows, summed in chunk order.
std::vector<double> chunked_backward(DataParallel& parallel, const std::vector<std::shared_ptr<InpaintPair>>& replicas,
                                     std::vector<Generator>& draws, const InpaintInputs& in, const Tensor& truth,
                                     const ChunkLossOf& loss_of) {
  const std::int64_t rows = truth.shape()[0];
  return summed(parallel.run([&](int c) -> DataParallel::Results {
    const ChunkRange r = chunk_range(rows, parallel.chunks(), c);
    if (r.size() == 0) return {};
    InpaintPair& p = *replicas[static_cast<std::size_t>(c)];
    const Critic critic = [&p](const Var& y) { return p.disc().forward(y); };
    const InpaintInputs chunk{rows_of(in.masked, r), rows_of(in.mask, r), rows_of(in.noise, r), rows_of(in.constraint, r),
                              rows_of(in.valid, r)};
    const ChunkLoss l = loss_of(p, critic, chunk, rows_of(truth, r), draws[static_cast<std::size_t>(c)]);
    const double share = static_cast<double>(r.size()) / static_cast<double>(rows);
    backward(mul(l.total, share));
    DataParallel::Results weighed{l.total.value().item() * share};
    for (double term : l.terms) weighed.push_back(term * share);
    return weighed;
  }), 1 + std::tuple_size_v<decltype(ChunkLoss::terms)>);
}

}  // namespace

Var inpaint_fill(InpaintGenerator& g, const InpaintInputs& in) {
  return g.forward(Var(in.masked), Var(in.mask), Var(in.noise), in.constraint.defined() ? Var(in.constraint) : Var());
}

GeneratorLoss generator_step_loss(InpaintGenerator& g, const Critic& critic, const InpaintInputs& in, const Tensor& truth,
                                  const DistanceMap& loss_distances, const InpaintLossWeights& w, Generator& gen) {
  std::vector<Var> fills{inpaint_fill(g, in)};
  for (int k = 1; k < w.variety; ++k) {
    InpaintInputs again = in;
    again.noise = inpaint_noise(in.noise.shape()[0], in.noise.shape()[1], in.valid, gen);
    fills.push_back(inpaint_fill(g, again));
  }
  return generator_loss_of_draws(critic, fills, truth, in.mask, loss_distances, w, in.valid);
}

InpaintPair::InpaintPair(std::shared_ptr<InpaintGenerator> g, std::shared_ptr<InpaintDiscriminator> d)
    : gen_(register_module("gen", std::move(g))), disc_(register_module("disc", std::move(d))) {}

InpaintChunkedIteration::InpaintChunkedIteration(InpaintGenerator& g, InpaintDiscriminator& d,
                                                 const InpaintConfig& config, int chunks, Ranks& ranks)
    : model_(borrowed(g), borrowed(d)),
      draws_(static_cast<std::size_t>(checked_chunks(chunks))),
      replicas_(make_replicas(config, draws_)),
      parallel_(model_, as_modules(replicas_), ranks, ReplicaBuffers::per_chunk) {}

InpaintIterationLosses InpaintChunkedIteration::run(Adam& opt_g, Adam& opt_d, const InpaintInputs& in,
                                                    const Tensor& truth, const DistanceMap& loss_distances,
                                                    const InpaintLossWeights& w, Generator& gen,
                                                    const GanStepCheck& step_ok) {
  for (Generator& g : draws_) g.seed(gen.next_u64());
  // The step's check (TrainingRun::step_ok) and, when it passes, its Adam step.
  const auto stepped = [&](GanStep step, const Metrics& terms, Adam& opt) {
    if (step_ok && !step_ok(step, terms)) return false;
    opt.step();
    return true;
  };
  InpaintIterationLosses l;
  opt_d.zero_grad();
  const std::vector<double> d = chunked_backward(
      parallel_, replicas_, draws_, in, truth,
      [&](InpaintPair& p, const Critic& critic, const InpaintInputs& chunk, const Tensor& chunk_truth, Generator& draws) {
        Var fill;
        {
          NoGradGuard no_grad;  // per thread: the D step does not train G
          fill = inpaint_fill(p.gen(), chunk);
        }
        const DiscriminatorLoss dl =
            discriminator_loss(critic, fill, chunk_truth, chunk.mask, loss_distances, w, draws, chunk.valid);
        return ChunkLoss{dl.total, {dl.real, dl.fake, dl.gp, 0.0}};
      });
  l.d = {scalar_var(d[0]), d[1], d[2], d[3]};
  l.skipped = !stepped(GanStep::discriminator, {{"L_D", d[0]}, {"real", d[1]}, {"fake", d[2]}, {"gp", d[3]}}, opt_d);
  if (l.skipped) return l;  // a skipped D step skips the G step too

  opt_g.zero_grad();
  const std::vector<double> g = chunked_backward(
      parallel_, replicas_, draws_, in, truth,
      [&](InpaintPair& p, const Critic& critic, const InpaintInputs& chunk, const Tensor& chunk_truth, Generator& draws) {
        const GeneratorLoss gl = generator_step_loss(p.gen(), critic, chunk, chunk_truth, loss_distances, w, draws);
        return ChunkLoss{gl.total, {gl.adversarial, gl.feat, gl.dis, gl.marginal}};
      });
  l.g = {scalar_var(g[0]), g[1], g[2], g[3], g[4]};
  l.skipped = !stepped(GanStep::generator, {{"L_G", g[0]}, {"adv", g[1]}, {"feat", g[2]}, {"dis", g[3]}}, opt_g);
  return l;
}

}  // namespace mograd
