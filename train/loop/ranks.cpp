#include "train/loop/ranks.h"

#include "tensor/error.h"

namespace mograd {
namespace {

class OneProcess final : public Ranks {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<std::vector<std::byte>> all_gather(std::span<const std::byte> mine, const std::string&) override {
    return {std::vector<std::byte>(mine.begin(), mine.end())};
  }
  void wait_for_every_rank(const std::string&, const std::function<void()>&) override {}
  void abort(int) override {}
};

std::unique_ptr<Ranks>& the_ranks() {
  static std::unique_ptr<Ranks> r = std::make_unique<OneProcess>();
  return r;
}

std::span<const std::byte> bytes_of(const std::string& s) { return std::as_bytes(std::span(s.data(), s.size())); }

std::string string_of(const std::vector<std::byte>& b) {
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

}  // namespace

Ranks& ranks() { return *the_ranks(); }

void set_ranks(std::unique_ptr<Ranks> r) {
  if (!r) fail("[ranks] no ranks given");
  the_ranks() = std::move(r);
}

AloneAmongRanks::AloneAmongRanks() : job_(std::move(the_ranks())) { the_ranks() = std::make_unique<OneProcess>(); }

AloneAmongRanks::~AloneAmongRanks() { the_ranks() = std::move(job_); }

bool on_any_rank(bool flag, const std::string& what) {
  if (ranks().size() == 1) return flag;
  const std::byte mine{static_cast<unsigned char>(flag)};
  for (const auto& b : ranks().all_gather(std::span(&mine, 1), what))
    if (b.size() == 1 && b[0] != std::byte{0}) return true;
  return false;
}

bool as_rank_0_says(bool flag, const std::string& what) {
  if (ranks().size() == 1) return flag;
  const std::byte mine{static_cast<unsigned char>(flag)};
  const auto all = ranks().all_gather(std::span(&mine, 1), what);
  return all.at(0).size() == 1 && all[0][0] != std::byte{0};
}

void require_same_on_every_rank(const std::string& value, const std::string& what) {
  if (ranks().size() == 1) return;
  const auto all = ranks().all_gather(bytes_of(value), what);
  for (std::size_t r = 1; r < all.size(); ++r)
    if (string_of(all[r]) != string_of(all[0]))
      fail("[mpi] {} differs between rank 0 and rank {} ({} against {}): every rank must run the same binary on the "
           "same data with the same options (docs/distributed.md)",
           what, r, string_of(all[0]), string_of(all[r]));
}

void require_one_rank(const std::string& command) {
  if (ranks().size() > 1)
    fail("[mpi] `mograd {}` runs in one process, not spread over {} ranks: run it without mpirun (or with -np 1); "
         "the trainings (`mograd train cleaner|regressor|inpaint`) and `mograd repro` are what run over ranks "
         "(docs/distributed.md)",
         command, ranks().size());
}

}  // namespace mograd
