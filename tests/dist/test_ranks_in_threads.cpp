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
#include "tests/support/module_support.h"
#include "tests/support/test_support.h"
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

// One step of a fixed cleaner on a fixed batch of 7 windows, cut into `chunks`, as `ranks` sees it.
StepResult one_step(int chunks, Ranks& ranks) {
  StepResult r;
  r.error = error_of([&] {
    Generator init(5);
    Cleaner model(CleanerConfig{.channels = {"a", "b", "c"}, .hidden = 8, .dropout = 0.3}, init);
    test::randomize_parameters(model, init, 0.3);  // the output layer starts at zero
    model.train();
    const Tensor noisy = test::random_tensor({6, 7, 3}, 11, 0.0, 1.0, Dtype::f32);
    const Tensor clean = test::random_tensor({6, 7, 3}, 12, 0.0, 1.0, Dtype::f32);
    const Tensor dt = Tensor::full({6, 7, 1}, 1.0 / 30.0);
    const Tensor distance_a = test::random_tensor({3, 6}, 13, -1.0, 1.0, Dtype::f32);
    CleanerStep step(model, chunks, ranks);
    Generator gen(9);
    r.loss = step.backward(clean, noisy, dt, distance_a, {}, gen);
    for (auto& [name, p] : model.named_parameters()) {
      const Tensor g = p.grad().value();
      std::vector<std::uint32_t> bits(static_cast<std::size_t>(g.numel()));
      std::memcpy(bits.data(), g.data<float>(), g.nbytes());
      r.grads.push_back(std::move(bits));
    }
  });
  return r;
}

// The step on `size` thread-ranks; results in rank order.
std::vector<StepResult> on_ranks(int chunks, int size,
                                 const std::function<void(std::vector<std::vector<std::byte>>&)>& tamper_rank_0 = {}) {
  Meeting meeting(size);
  std::vector<StepResult> out(static_cast<std::size_t>(size));
  std::vector<std::thread> threads;
  for (int r = 0; r < size; ++r)
    threads.emplace_back([&, r] {
      ThreadRank rank(meeting, r, size, r == 0 ? tamper_rank_0 : nullptr);
      out[static_cast<std::size_t>(r)] = one_step(chunks, rank);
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
  require_one_rank("train inpaint");
}

}  // namespace
}  // namespace mograd
