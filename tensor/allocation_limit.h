#pragma once
// A bound on the tensor storage one thread may allocate while a scope lives.
//
// Why: a model is built from a checkpoint's config before its weights are copied in, and the
// config's sizes are only the file's word — a 7 kB file can declare an LSTM of 60 000 units
// (56 GiB) or a billion-unit layer. Under the limit the first allocation past it throws a
// mograd::Error naming what was being built, instead of std::bad_alloc or the OOM killer.
// One mechanism for every loader, so no model needs a hand-kept parameter formula.
//
// Only Tensor storage is counted (Tensor::empty and everything built on it), on the thread
// that created the scope, as it is allocated: frees are not given back (a model's
// construction makes few temporaries, and the bound is what the whole build may cost).
// Each tensor is charged its bytes plus kPerTensorBytes, the objects around it (its storage
// block and control block, the module and parameter entries that hold it): a config can
// also declare a trillion layers of one unit, whose tensors are a few bytes each but whose
// millions of modules are gigabytes and minutes. Scopes nest, and the innermost one counts.
#include <cstddef>
#include <string>

namespace mograd {

class AllocationLimit {
 public:
  // `what` starts the error: "<what>: building it needs more than N MiB of tensors".
  AllocationLimit(std::size_t max_bytes, std::string what);
  ~AllocationLimit();
  AllocationLimit(const AllocationLimit&) = delete;
  AllocationLimit& operator=(const AllocationLimit&) = delete;

  // What a tensor costs beside its values, charged with each (an estimate, generous: a
  // model has hundreds of tensors, a bound of 64 MiB leaves room for 65 536).
  static constexpr std::size_t kPerTensorBytes = 1024;

  std::size_t used_bytes() const { return used_; }

  // Counts a tensor of `bytes` (plus kPerTensorBytes) against this thread's innermost scope
  // (none: free);
  // throws when it would pass the limit. Called by Tensor::empty before it allocates.
  static void charge(std::size_t bytes);

 private:
  std::size_t max_bytes_, used_ = 0;
  std::string what_;
  AllocationLimit* outer_;
};

}  // namespace mograd
