#pragma once
// Data-parallel training steps on a CPU's cores.
//
// A batch is cut along its batch axis into a fixed number of chunks; chunk c runs its
// forward and backward pass on replica c of the model — a module of the same architecture
// whose parameters and buffers alias the model's storage, but which records its own graph
// and holds its own gradients — and the replicas' gradients are then added into the
// model's, in chunk order. The optimizer steps the model as usual: the replicas see the
// update, since they share its storage.
//
// Why: at the thesis's shapes (batch 32, 128 hidden) a recurrent step's products are too
// small to split over two threads — waking the team and meeting at a barrier costs more
// than half a product saves — while two independent halves of the batch keep each core
// busy for a whole step with no barrier until the gradients are summed.
//
// Determinism: the chunks, and the order their gradients are added in, do not depend on
// the thread count (each chunk runs on one thread, its kernels single-threaded), so one
// and two threads give the same bits.
//
// Over several processes (`mpirun`, train/loop/ranks.h) rank r runs the chunks
// chunk_range(chunks, ranks, r) alone; every rank then gathers every chunk's gradients
// and adds them in chunk order, as one process would: the same bits at any rank count
// that keeps the chunks, and every rank's model stays identical without a broadcast.
//
// Buffers updated in a training forward (BatchNorm's running statistics) need
// ReplicaBuffers::per_chunk: each replica then holds its own copy of the model's weights and
// buffers, refreshed before every step, so that each chunk normalises with its own batch
// statistics (those of its rows, as a BatchNorm batch of that size would) and updates its own
// copy of the running statistics; after the step each buffer of the model becomes the mean,
// summed in chunk order, of the chunks' updated copies (of those that changed it). Every rank
// gathers every chunk's buffers with its gradients, so the replicas stay identical at any
// rank count. With one chunk this is exactly the whole batch's BatchNorm.
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "layers/module.h"
#include "train/loop/ranks.h"

namespace mograd {

// Rows [begin, end) of chunk c when `rows` are cut into `chunks` near-equal parts.
struct ChunkRange {
  std::int64_t begin, end;
  std::int64_t size() const { return end - begin; }
};
ChunkRange chunk_range(std::int64_t rows, int chunks, int c);

// Fails unless `chunks` can be spread over the ranks (at least one each): for a training to
// refuse before it writes anything, as DataParallel would at its first batch.
void require_chunks_for_ranks(int chunks, const Ranks& ranks = mograd::ranks());

// How replicas hold the model's state: sharing its storage (nothing is updated in the
// forward pass), or a copy per chunk whose updates are averaged back (see above).
enum class ReplicaBuffers { shared, per_chunk };

class DataParallel {
 public:
  // `replicas` (at least one, one per chunk) are modules of `model`'s architecture; their
  // weights are irrelevant: before every step they are aliased to the model's (shared) or
  // overwritten with a copy of them (per_chunk: the replicas must then have storage of their
  // own, as newly built modules do). There must be at least as many chunks as `ranks`.
  DataParallel(Module& model, std::vector<std::shared_ptr<Module>> replicas, Ranks& ranks = mograd::ranks(),
               ReplicaBuffers buffers = ReplicaBuffers::shared);

  int chunks() const { return static_cast<int>(replicas_.size()); }
  Module& replica(int c) const { return *replicas_.at(static_cast<std::size_t>(c)); }

  // Calls chunk(c) for every chunk c of this rank — in parallel over the process's threads
  // when there are several — each of which records a loss through replica(c) alone, calls
  // backward() on it and returns the numbers it wants back (its loss terms, say); then adds
  // every chunk's parameter gradients, those of other ranks included, into the model's
  // .grad(), chunk 0 first, and returns every chunk's numbers in chunk order. The caller
  // weighs each chunk's loss by its share of the batch.
  using Results = std::vector<double>;
  std::vector<Results> run(const std::function<Results(int c)>& chunk);

 private:
  Module& model_;
  std::vector<std::shared_ptr<Module>> replicas_;
  Ranks& ranks_;
  ReplicaBuffers buffers_;
  ChunkRange mine_;  // the chunks this rank runs
};

}  // namespace mograd
