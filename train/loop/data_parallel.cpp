#include "train/loop/data_parallel.h"

#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"

namespace mograd {

ChunkRange chunk_range(std::int64_t rows, int chunks, int c) {
  if (chunks < 1 || c < 0 || c >= chunks) fail("[data parallel] chunk {} of {} does not exist", c, chunks);
  return {rows * c / chunks, rows * (c + 1) / chunks};
}

DataParallel::DataParallel(Module& model, std::vector<std::shared_ptr<Module>> replicas)
    : model_(model), replicas_(std::move(replicas)) {
  if (replicas_.empty()) fail("[data parallel] needs at least one replica of {}", model.describe());
  for (const auto& r : replicas_)
    if (!r) fail("[data parallel] a replica of {} is null", model.describe());
}

void DataParallel::run(const std::function<void(int c)>& chunk) {
  auto params = model_.named_parameters();
  std::vector<std::vector<std::pair<std::string, Var>>> replica_params;
  for (const auto& r : replicas_) {
    // Aliased anew every step: the model's tensors may have been replaced since the last
    // one (normalisation fitted, a checkpoint loaded into new storage).
    r->alias_state_of(model_);
    r->train(model_.is_training());
    r->zero_grad();
    replica_params.push_back(r->named_parameters());
    for (std::size_t i = 0; i < params.size(); ++i) replica_params.back()[i].second.set_requires_grad(params[i].second.requires_grad());
  }
  parallel_for(chunks(), 1, [&](std::int64_t c0, std::int64_t c1) {
    for (std::int64_t c = c0; c < c1; ++c) chunk(static_cast<int>(c));
  });
  for (std::size_t i = 0; i < params.size(); ++i) {
    Tensor sum;
    for (const auto& rp : replica_params) {
      const Var& g = rp[i].second.grad();
      if (!g.defined()) continue;  // the parameter took no part in this chunk's loss (or the chunk is empty)
      sum = sum.defined() ? add(sum, g.value()) : g.value().clone();
    }
    if (sum.defined()) params[i].second.accumulate_grad(sum);
  }
}

}  // namespace mograd
