#include "train/loop/data_parallel.h"

#include <algorithm>
#include <cstring>

#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

using Parameters = std::vector<std::pair<std::string, Var>>;
using Buffers = std::vector<std::pair<std::string, Tensor>>;

// A chunk's gradients (undefined where the parameter took no part), its buffers after the
// forward pass (ReplicaBuffers::per_chunk only) and its numbers.
struct ChunkOutput {
  std::vector<Tensor> grads;
  std::vector<Tensor> buffers;
  DataParallel::Results results;
};

bool same_bytes(const Tensor& a, const Tensor& b) { return std::memcmp(a.raw(), b.raw(), a.nbytes()) == 0; }

// The replica's training modes become the model's, module by module (a frozen part may be
// in evaluation mode while the rest trains). Top down: train() sets a module's subtree.
void mirror_modes(const Module& model, Module& replica) {
  replica.train(model.is_training());
  const auto from = model.named_children();
  const auto to = replica.named_children();
  for (std::size_t i = 0; i < from.size() && i < to.size(); ++i) mirror_modes(*from[i].second, *to[i].second);
}

// The model's buffer i becomes the mean, summed in chunk order, of the chunks' copies that
// differ from it (a chunk that ran no forward pass, or one that does not update it, leaves
// its copy as it was): the same bits on every rank, since every rank has every chunk's.
// Copies that all agree are taken as they are, not averaged (a sum of three equal floats
// times 1/3 need not give the float back): a count of batches, or a state that depends on
// the weights alone, stays exact.
void average_buffers(const Buffers& model, const std::vector<ChunkOutput>& chunks) {
  for (std::size_t i = 0; i < model.size(); ++i) {
    const Tensor& before = model[i].second;
    std::vector<const Tensor*> changed;
    for (const ChunkOutput& c : chunks)
      if (!same_bytes(c.buffers[i], before)) changed.push_back(&c.buffers[i]);
    if (changed.empty()) continue;
    const bool agree = std::all_of(changed.begin(), changed.end(), [&](const Tensor* b) { return same_bytes(*b, *changed[0]); });
    Tensor target = before;  // a handle on the model's storage, which its modules point at
    if (agree) {
      target.copy_from(*changed[0]);
      continue;
    }
    Tensor sum = changed[0]->clone();
    for (std::size_t c = 1; c < changed.size(); ++c) sum = add(sum, *changed[c]);
    target.copy_from(mul_scalar(sum, 1.0 / static_cast<double>(changed.size())));
  }
}

void append(std::vector<std::byte>& out, const void* p, std::size_t n) {
  const auto* b = static_cast<const std::byte*>(p);
  out.insert(out.end(), b, b + n);
}

// This rank's chunks as bytes, in order: per parameter a defined flag and the gradient's
// elements, then the number of results and the results.
std::vector<std::byte> encode(const std::vector<ChunkOutput>& chunks) {
  std::vector<std::byte> out;
  for (const ChunkOutput& c : chunks) {
    for (const Tensor& g : c.grads) {
      const unsigned char defined = g.defined();
      append(out, &defined, 1);
      if (g.defined()) append(out, g.raw(), g.nbytes());
    }
    for (const Tensor& b : c.buffers) append(out, b.raw(), b.nbytes());
    const std::uint64_t n = c.results.size();
    append(out, &n, sizeof n);
    append(out, c.results.data(), n * sizeof(double));
  }
  return out;
}

// Reads what encode wrote for `count` chunks of a model with parameters `params`.
class Decoder {
 public:
  Decoder(const std::vector<std::byte>& bytes, int rank) : bytes_(bytes), rank_(rank) {}
  ChunkOutput chunk(const Parameters& params, const Buffers& buffers) {
    ChunkOutput c;
    for (const auto& [name, p] : params) {
      unsigned char defined = 0;
      read(&defined, 1, name);
      Tensor g;
      if (defined) {
        g = Tensor::empty(p.value().shape(), p.value().dtype());
        read(g.raw(), g.nbytes(), name);
      }
      c.grads.push_back(std::move(g));
    }
    for (const auto& [name, b] : buffers) {
      Tensor t = Tensor::empty(b.shape(), b.dtype());
      read(t.raw(), t.nbytes(), name);
      c.buffers.push_back(std::move(t));
    }
    std::uint64_t n = 0;
    read(&n, sizeof n, "the results");
    if (n > (bytes_.size() - at_) / sizeof(double)) fail_short("the results");
    c.results.resize(n);
    read(c.results.data(), n * sizeof(double), "the results");
    return c;
  }
  void expect_end() const {
    if (at_ != bytes_.size())
      fail("[data parallel] rank {} sent {} bytes more than its chunks' gradients: do the ranks train the same model?",
           rank_, bytes_.size() - at_);
  }

 private:
  void read(void* to, std::size_t n, const std::string& what) {
    if (n > bytes_.size() - at_) fail_short(what);
    if (n == 0) return;  // `to` may be null then (an empty vector's data()), which memcpy may not take
    std::memcpy(to, bytes_.data() + at_, n);
    at_ += n;
  }
  [[noreturn]] void fail_short(const std::string& what) const {
    fail("[data parallel] rank {}'s gradients end before {}: do the ranks train the same model?", rank_, what);
  }
  const std::vector<std::byte>& bytes_;
  int rank_;
  std::size_t at_ = 0;
};

}  // namespace

ChunkRange chunk_range(std::int64_t rows, int chunks, int c) {
  if (chunks < 1 || c < 0 || c >= chunks) fail("[data parallel] chunk {} of {} does not exist", c, chunks);
  return {rows * c / chunks, rows * (c + 1) / chunks};
}

void require_chunks_for_ranks(int chunks, const Ranks& ranks) {
  if (chunks < ranks.size())
    fail("[data parallel] {} chunks cannot be spread over {} ranks: give at least as many chunks as ranks (--chunks "
         "{}); the chunk count, not the rank count, decides the results",
         chunks, ranks.size(), ranks.size());
}

DataParallel::DataParallel(Module& model, std::vector<std::shared_ptr<Module>> replicas, Ranks& ranks,
                           ReplicaBuffers buffers)
    : model_(model), replicas_(std::move(replicas)), ranks_(ranks), buffers_(buffers) {
  if (replicas_.empty()) fail("[data parallel] needs at least one replica of {}", model.describe());
  for (const auto& r : replicas_)
    if (!r) fail("[data parallel] a replica of {} is null", model.describe());
  require_chunks_for_ranks(chunks(), ranks_);
  mine_ = chunk_range(chunks(), ranks_.size(), ranks_.rank());
}

std::vector<DataParallel::Results> DataParallel::run(const std::function<Results(int c)>& chunk) {
  Parameters params = model_.named_parameters();
  const Buffers buffers = buffers_ == ReplicaBuffers::per_chunk ? model_.named_buffers() : Buffers{};
  for (std::int64_t c = mine_.begin; c < mine_.end; ++c) {
    Module& r = *replicas_[static_cast<std::size_t>(c)];
    if (buffers_ == ReplicaBuffers::shared) {
      // Aliased anew every step: the model's tensors may have been replaced since the last
      // one (normalisation fitted, a checkpoint loaded into new storage).
      r.alias_state_of(model_);
    } else {
      // Copied into the replica's own storage, which the chunk's forward pass may update.
      r.load_state_dict(model_.state_dict());
    }
    mirror_modes(model_, r);
    r.zero_grad();
    Parameters rp = r.named_parameters();
    for (std::size_t i = 0; i < params.size(); ++i) rp[i].second.set_requires_grad(params[i].second.requires_grad());
  }
  std::vector<ChunkOutput> outputs(static_cast<std::size_t>(chunks()));
  parallel_for(mine_.size(), 1, [&](std::int64_t c0, std::int64_t c1) {
    for (std::int64_t c = mine_.begin + c0; c < mine_.begin + c1; ++c) outputs[c].results = chunk(static_cast<int>(c));
  });
  for (std::int64_t c = mine_.begin; c < mine_.end; ++c) {
    // The parameter took no part in this chunk's loss (or the chunk is empty): undefined.
    for (const auto& [name, p] : replicas_[static_cast<std::size_t>(c)]->named_parameters())
      outputs[c].grads.push_back(p.grad().defined() ? p.grad().value() : Tensor());
    if (buffers_ == ReplicaBuffers::per_chunk)
      for (const auto& [name, b] : replicas_[static_cast<std::size_t>(c)]->named_buffers()) outputs[c].buffers.push_back(b);
  }
  if (ranks_.size() > 1) {
    const std::vector<ChunkOutput> local(outputs.begin() + mine_.begin, outputs.begin() + mine_.end);
    const std::vector<std::byte> sent = encode(local);
    const auto all = ranks_.all_gather(sent, "the chunks' gradients");
    for (int r = 0; r < ranks_.size(); ++r) {
      if (r == ranks_.rank()) continue;
      Decoder in(all[static_cast<std::size_t>(r)], r);
      const ChunkRange theirs = chunk_range(chunks(), ranks_.size(), r);
      for (std::int64_t c = theirs.begin; c < theirs.end; ++c) outputs[c] = in.chunk(params, buffers);
      in.expect_end();
    }
  }
  for (std::size_t i = 0; i < params.size(); ++i) {
    Tensor sum;
    for (const ChunkOutput& o : outputs) {  // chunk order: the same bits at any thread or rank count
      const Tensor& g = o.grads[i];
      if (!g.defined()) continue;
      sum = sum.defined() ? add(sum, g) : g.clone();
    }
    if (sum.defined()) params[i].second.accumulate_grad(sum);
  }
  if (buffers_ == ReplicaBuffers::per_chunk) average_buffers(buffers, outputs);
  std::vector<Results> results;
  for (ChunkOutput& o : outputs) results.push_back(std::move(o.results));
  return results;
}

}  // namespace mograd
