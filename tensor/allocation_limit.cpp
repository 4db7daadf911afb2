#include "tensor/allocation_limit.h"

#include <cstdint>

#include "tensor/error.h"

namespace mograd {
namespace {

thread_local AllocationLimit* t_innermost = nullptr;

std::string human_bytes(std::size_t bytes) {
  const double b = static_cast<double>(bytes);
  if (b < 1024.0 * 1024.0) return fmt::format("{:.1f} KiB", b / 1024.0);
  if (b < 1024.0 * 1024.0 * 1024.0) return fmt::format("{:.1f} MiB", b / (1024.0 * 1024.0));
  return fmt::format("{:.1f} GiB", b / (1024.0 * 1024.0 * 1024.0));
}

}  // namespace

AllocationLimit::AllocationLimit(std::size_t max_bytes, std::string what)
    : max_bytes_(max_bytes), what_(std::move(what)), outer_(t_innermost) {
  t_innermost = this;
}

AllocationLimit::~AllocationLimit() { t_innermost = outer_; }

void AllocationLimit::charge(std::size_t bytes) {
  AllocationLimit* limit = t_innermost;
  if (limit == nullptr) return;
  // Past the bound anyway when adding the object cost would overflow (a declared size near 2^64).
  bytes = bytes > SIZE_MAX - kPerTensorBytes ? SIZE_MAX : bytes + kPerTensorBytes;
  if (bytes > limit->max_bytes_ - limit->used_)
    fail("{}: building it needs more than {} of tensors (it had {} and asked for {} more)", limit->what_,
         human_bytes(limit->max_bytes_), human_bytes(limit->used_), human_bytes(bytes));
  limit->used_ += bytes;
}

}  // namespace mograd
