#pragma once
// The GAN's training iteration in chunks (`mograd train inpaint --chunks K`), what spreads it
// over MPI ranks as over threads (train/loop/data_parallel.h): the batch is cut into K
// chunks, each run on a replica of both networks; the D step and then the G step each sum
// the chunks' gradients in chunk order before their Adam step, on every rank alike.
//
// - The critic's spectral norms advance their power iteration in every training forward
//   pass; it depends on the weights and the vectors alone, not on the batch, so every chunk's
//   replica (ReplicaBuffers::per_chunk: its own copy, refreshed before each of the two steps)
//   ends with the same u and v, which become the model's as they are: identical on every rank.
// - Randomness inside a chunk (the generator's dropout, the penalty's interpolation weights
//   t) comes from a generator of the chunk's own, reseeded from the run's generator at each
//   batch: the draws depend on the chunk count, not on the threads or ranks.
// - The gradient penalty's double backward runs inside each chunk, on its replica.
// So K decides the bits; K = 1 is not the unchunked iteration (inpaint_iteration in
// inpaint_training.h), whose draws come from the run's generator itself.
#include <memory>
#include <vector>

#include "train/loop/data_parallel.h"
#include "train/models/inpaint_training.h"

namespace mograd {

// G(X_i) for the generator's inputs.
Var inpaint_fill(InpaintGenerator& g, const InpaintInputs& in);

// L_G of `g` on `in`: of its one fill, or with w.variety = K > 1 of K fills, the K − 1 beyond
// the first from noise drawn from `gen` (generator_loss_of_draws).
GeneratorLoss generator_step_loss(InpaintGenerator& g, const Critic& critic, const InpaintInputs& in, const Tensor& truth,
                                  const DistanceMap& loss_distances, const InpaintLossWeights& w, Generator& gen);

// Both networks as one module ("gen.", "disc."), for the chunks' replicas. Does not own them.
class InpaintPair final : public Module {
 public:
  InpaintPair(std::shared_ptr<InpaintGenerator> g, std::shared_ptr<InpaintDiscriminator> d);
  std::string describe() const override { return "InpaintPair(generator, critic)"; }
  InpaintGenerator& gen() { return *gen_; }
  InpaintDiscriminator& disc() { return *disc_; }

 private:
  std::shared_ptr<InpaintGenerator> gen_;
  std::shared_ptr<InpaintDiscriminator> disc_;
};

class InpaintChunkedIteration {
 public:
  // g and d are the model, built from `config` (the one with the fitted distance scale).
  InpaintChunkedIteration(InpaintGenerator& g, InpaintDiscriminator& d, const InpaintConfig& config, int chunks,
                          Ranks& ranks = mograd::ranks());
  // inpaint_iteration's contract, the chunks' losses summed by their share of the rows.
  InpaintIterationLosses run(Adam& opt_g, Adam& opt_d, const InpaintInputs& in, const Tensor& truth,
                             const DistanceMap& loss_distances, const InpaintLossWeights& w, Generator& gen,
                             const GanStepCheck& step_ok = {});

 private:
  InpaintPair model_;
  std::vector<Generator> draws_;  // chunk c's dropout and t; replica c's dropout points here
  std::vector<std::shared_ptr<InpaintPair>> replicas_;
  DataParallel parallel_;
};

}  // namespace mograd
