// The data-parallel step spread over ranks (train/loop/data_parallel.h, ranks.h), without MPI:
// ranks are threads of this process meeting at an in-memory all-gather, so the encoding,
// exchange and chunk-order sum of the gradients are tested in every build. tests/dist/*.sh
// run the same over MPI.
#include <gtest/gtest.h>

#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <functional>
#include <mutex>
#include <thread>

#include "tensor/parallel.h"
#include "tests/support/fixed_cleaner_step.h"
#include "tests/support/test_support.h"
#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/batch_norm.h"
#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/loop/data_parallel.h"
#include "train/loop/ranks.h"
#include "train/models/cleaner_step.h"

namespace mograd {
namespace {

using test::error_of;

// Where `size` thread-ranks meet: every all_gather waits for all, then hands each the lot.
class Meeting {
 public:
  explicit Meeting(int size) : size_(size), slots_(static_cast<std::size_t>(size)) {}
  std::vector<std::vector<std::byte>> all_gather(int rank, std::span<const std::byte> mine) {
    std::unique_lock lock(mutex_);
    const long round = round_;
    slots_[static_cast<std::size_t>(rank)].assign(mine.begin(), mine.end());
    if (++arrived_ == size_) {
      result_ = slots_;
      arrived_ = 0;
      ++round_;
      changed_.notify_all();
    } else {
      changed_.wait(lock, [&] { return round_ != round; });
    }
    return result_;  // the next round cannot start before every rank of this one has copied it
  }

 private:
  int size_, arrived_ = 0;
  long round_ = 0;
  std::vector<std::vector<std::byte>> slots_, result_;
  std::mutex mutex_;
  std::condition_variable changed_;
};

class ThreadRank final : public Ranks {
 public:
  // `tamper` may change what this rank receives (a hostile or broken peer).
  ThreadRank(Meeting& m, int rank, int size, std::function<void(std::vector<std::vector<std::byte>>&)> tamper = {})
      : meeting_(m), rank_(rank), size_(size), tamper_(std::move(tamper)) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::vector<std::vector<std::byte>> all_gather(std::span<const std::byte> mine, const std::string&) override {
    auto all = meeting_.all_gather(rank_, mine);
    if (tamper_) tamper_(all);
    return all;
  }
  void wait_for_every_rank(const std::string& what, const std::function<void()>&) override { all_gather({}, what); }
  void abort(int) override {}

 private:
  Meeting& meeting_;
  int rank_, size_;
  std::function<void(std::vector<std::vector<std::byte>>&)> tamper_;
};

struct StepResult {
  CleanerStepLoss loss;
  std::vector<std::vector<std::uint32_t>> grads;  // the floats' bits
  std::string error;
};

// The floats' bits.
std::vector<std::uint32_t> bits_of(const Tensor& t) {
  std::vector<std::uint32_t> bits(static_cast<std::size_t>(t.numel()));
  std::memcpy(bits.data(), t.data<float>(), t.nbytes());
  return bits;
}

// The fixed cleaner step (tests/support/fixed_cleaner_step.h), cut into `chunks`, as `ranks` sees it.
StepResult one_step(int chunks, Ranks& ranks) {
  StepResult r;
  r.error = error_of([&] {
    const test::FixedCleanerStep step = test::fixed_cleaner_step(chunks, 0.3, ranks);
    r.loss = step.loss;
    for (const Tensor& g : step.grads) {
      if (!g.defined()) fail("a parameter of the cleaner took no part in the step");
      r.grads.push_back(bits_of(g));
    }
  });
  return r;
}

// One step of a BatchNorm (ReplicaBuffers::per_chunk) on a fixed batch [7, 5, 3] cut into
// `chunks`, as `ranks` sees it: its gradients' and its running statistics' bits after it.
StepResult batch_norm_step(int chunks, Ranks& ranks) {
  StepResult r;
  r.error = error_of([&] {
    BatchNorm1D model(3);
    std::vector<std::shared_ptr<Module>> replicas;
    for (int c = 0; c < chunks; ++c) replicas.push_back(std::make_shared<BatchNorm1D>(3));
    model.train();
    DataParallel parallel(model, replicas, ranks, ReplicaBuffers::per_chunk);
    const Tensor x = test::random_tensor({7, 5, 3}, 21, -1.0, 2.0, Dtype::f32);
    const Tensor weights = test::random_tensor({7, 5, 3}, 22, -1.0, 1.0, Dtype::f32);
    parallel.run([&](int c) -> DataParallel::Results {
      const ChunkRange rows = chunk_range(7, chunks, c);
      const auto part = [&](const Tensor& t) { return Var(slice(t, 0, rows.begin, rows.end)); };
      const Var y = dynamic_cast<BatchNorm1D&>(parallel.replica(c)).forward(part(x));
      backward(mul(sum(mul(y, part(weights))), static_cast<double>(rows.size()) / 7.0));
      return {};
    });
    for (auto& [name, p] : model.named_parameters()) r.grads.push_back(bits_of(p.grad().value()));
    for (auto& [name, b] : model.named_buffers())
      if (b.dtype() == Dtype::f32) r.grads.push_back(bits_of(b));
    r.loss.total = model.num_batches_tracked();
  });
  return r;
}

// `step` on `size` thread-ranks; results in rank order.
std::vector<StepResult> on_ranks(int chunks, int size,
                                 const std::function<void(std::vector<std::vector<std::byte>>&)>& tamper_rank_0 = {},
                                 StepResult (*step)(int, Ranks&) = one_step) {
  Meeting meeting(size);
  std::vector<StepResult> out(static_cast<std::size_t>(size));
  std::vector<std::thread> threads;
  for (int r = 0; r < size; ++r)
    threads.emplace_back([&, r] {
      ThreadRank rank(meeting, r, size, r == 0 ? tamper_rank_0 : nullptr);
      out[static_cast<std::size_t>(r)] = step(chunks, rank);
    });
  for (std::thread& t : threads) t.join();
  return out;
}

class RanksInThreads : public ::testing::Test {
 protected:
  void SetUp() override {
    threads_ = num_threads();
    set_num_threads(1);  // each thread-rank runs its chunks itself, as one MPI rank with --threads 1
  }
  void TearDown() override { set_num_threads(threads_); }
  int threads_ = 1;
};

TEST_F(RanksInThreads, EveryRankGetsTheBitsOfOneProcess) {
  for (const auto& [chunks, size] : {std::pair{2, 2}, std::pair{3, 2}, std::pair{7, 3}}) {
    const StepResult alone = one_step(chunks, ranks());  // this process alone
    ASSERT_EQ(alone.error, "(no error)");
    for (const StepResult& r : on_ranks(chunks, size)) {
      ASSERT_EQ(r.error, "(no error)") << chunks << " chunks on " << size << " ranks";
      EXPECT_EQ(r.loss.total, alone.loss.total) << chunks << " chunks on " << size << " ranks";
      EXPECT_EQ(r.loss.mse, alone.loss.mse);
      EXPECT_EQ(r.loss.der, alone.loss.der);
      EXPECT_EQ(r.loss.dis, alone.loss.dis);
      EXPECT_EQ(r.grads, alone.grads) << chunks << " chunks on " << size << " ranks";  // bit for bit
    }
  }
}

// Each chunk normalises with its own rows' statistics and updates its own copy of the running
// statistics; their mean, in chunk order, is the model's on every rank, as in one process.
TEST_F(RanksInThreads, PerChunkBatchNormStatisticsAreTheSameOnEveryRank) {
  for (const auto& [chunks, size] : {std::pair{2, 2}, std::pair{3, 2}, std::pair{4, 3}}) {
    const StepResult alone = batch_norm_step(chunks, ranks());
    ASSERT_EQ(alone.error, "(no error)");
    EXPECT_EQ(alone.loss.total, 1.0);  // every chunk counted the batch once; their mean is one batch
    for (const StepResult& r : on_ranks(chunks, size, {}, batch_norm_step)) {
      ASSERT_EQ(r.error, "(no error)") << chunks << " chunks on " << size << " ranks";
      EXPECT_EQ(r.grads, alone.grads) << chunks << " chunks on " << size << " ranks";  // gradients and statistics
      EXPECT_EQ(r.loss.total, alone.loss.total);
    }
  }
}

// One chunk is the whole batch's BatchNorm: the running statistics of a plain forward pass.
TEST_F(RanksInThreads, OneChunkIsTheWholeBatchsBatchNorm) {
  const StepResult chunked = batch_norm_step(1, ranks());
  ASSERT_EQ(chunked.error, "(no error)");
  BatchNorm1D plain(3);
  plain.train();
  plain.forward(Var(test::random_tensor({7, 5, 3}, 21, -1.0, 2.0, Dtype::f32)));
  const std::size_t params = plain.named_parameters().size();
  EXPECT_EQ(chunked.grads.at(params), bits_of(plain.running_mean()));
  EXPECT_EQ(chunked.grads.at(params + 1), bits_of(plain.running_var()));
}

TEST_F(RanksInThreads, RefusesFewerChunksThanRanks) {
  for (const StepResult& r : on_ranks(2, 3)) EXPECT_NE(r.error.find("2 chunks cannot be spread over 3 ranks"), std::string::npos) << r.error;
}

TEST_F(RanksInThreads, ABrokenPeersGradientsAreAnErrorNotACrash) {
  const auto truncated = on_ranks(2, 2, [](auto& all) {
    if (all[1].size() > 8) all[1].resize(all[1].size() / 2);
  });
  EXPECT_NE(truncated[0].error.find("rank 1's gradients end before"), std::string::npos) << truncated[0].error;
  const auto padded = on_ranks(2, 2, [](auto& all) {
    if (all[1].size() > 8) all[1].resize(all[1].size() + 3);
  });
  EXPECT_NE(padded[0].error.find("rank 1 sent 3 bytes more"), std::string::npos) << padded[0].error;
}

TEST(Ranks, OneProcessAgreesWithItself) {
  EXPECT_EQ(ranks().size(), 1);
  EXPECT_TRUE(on_any_rank(true, "test"));
  EXPECT_FALSE(as_rank_0_says(false, "test"));
  require_same_on_every_rank("anything", "test");
  require_one_rank("synth");
}

}  // namespace
}  // namespace mograd
