#include "train/models/cleaner_step.h"

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "tensor/error.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

int checked_chunks(int chunks) {
  if (chunks < 1) fail("[cleaner step] {} chunks: at least 1 is needed", chunks);
  return chunks;
}

// Replica c draws its (unused: aliased away) initial weights and then its dropout from dropout[c].
std::vector<std::shared_ptr<Cleaner>> make_replicas(const Cleaner& model, std::vector<Generator>& dropout) {
  std::vector<std::shared_ptr<Cleaner>> out;
  for (Generator& g : dropout) out.push_back(std::make_shared<Cleaner>(model.config(), g));
  return out;
}

std::vector<std::shared_ptr<Module>> as_modules(const std::vector<std::shared_ptr<Cleaner>>& replicas) {
  return {replicas.begin(), replicas.end()};
}

}  // namespace

CleanerStep::CleanerStep(Cleaner& model, int chunks, Ranks& ranks)
    : model_(model),
      dropout_(static_cast<std::size_t>(checked_chunks(chunks))),
      replicas_(make_replicas(model, dropout_)),
      parallel_(model, as_modules(replicas_), ranks) {}

CleanerStepLoss CleanerStep::backward(const Tensor& clean, const Tensor& noisy, const Tensor& dt,
                                      const DistanceMap& loss_distances, const CleanerLossWeights& weights, Generator& gen) {
  const std::int64_t rows = noisy.shape()[1];
  const int chunks = parallel_.chunks();
  for (Generator& g : dropout_) g.seed(gen.next_u64());
  const std::vector<DataParallel::Results> parts = parallel_.run([&](int c) -> DataParallel::Results {
    const ChunkRange r = chunk_range(rows, chunks, c);
    if (r.size() == 0) return {0, 0, 0, 0};
    Cleaner& replica = *replicas_[static_cast<std::size_t>(c)];
    const auto part = [&](const Tensor& t) { return slice(t, 1, r.begin, r.end); };
    const Tensor noisy_c = part(noisy);
    const Tensor dt_c = part(dt);
    const CleanerLoss loss = cleaner_loss(replica.forward(noisy_c, dt_c), part(clean), noisy_c, dt_c, loss_distances,
                                          model_.config().order, weights);
    const double share = static_cast<double>(r.size()) / static_cast<double>(rows);
    mograd::backward(mul(loss.total, share));
    return {loss.total.value().item() * share, loss.mse * share, loss.der * share, loss.dis * share};
  });
  CleanerStepLoss sum;
  for (const DataParallel::Results& p : parts) {  // chunk order: the same sum at any thread or rank count
    sum.total += p.at(0);
    sum.mse += p.at(1);
    sum.der += p.at(2);
    sum.dis += p.at(3);
  }
  return sum;
}

}  // namespace mograd
