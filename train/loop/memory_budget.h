#pragma once
// Bounds, checked up front, on what an option makes a command allocate: a value that cannot
// fit is refused with an error naming the option and the largest value that would, rather
// than ending in std::bad_alloc (or the OOM killer) after minutes of work.
//
// The bound is the kernel's MemAvailable (/proc/meminfo: what it can give a new allocation
// without swapping, reclaimable page cache included), read when the check runs: the machine
// is shared, so its total says little about what one command may take. Where /proc/meminfo
// cannot be read (not Linux, a sandbox), a fixed 8 GiB stands in. MOGRAD_MAX_MEMORY
// (bytes, or with a K, M or G suffix) lowers the bound: a share of a shared machine. The callers' estimates
// are measured peaks rounded up (about three times, for a training's activations): what is
// refused would not fit, or come within that margin of not fitting, and a value under the
// bound may still not fit beside other programs started later.
#include <cstdint>
#include <string>

namespace mograd {

std::uint64_t available_memory_bytes();

// Fails unless `value` units of `bytes_per_unit` each fit in the available memory:
// "--drift-minutes must be <= 912 on this machine (100000 would need 325.9 GiB for the drift
// sequence and its cleaning; 3.1 GiB are available)". `option` names the option, `for_what`
// what the memory is for.
// `reserved`: bytes already planned for (a model's weights and optimizer state), which the
// value's share must fit beside.
void require_memory_for(const std::string& option, double value, double bytes_per_unit, const std::string& for_what,
                        double reserved = 0.0);
// Fails unless `bytes` fit: "<what> would need 41.2 GiB, and 21.9 GiB are available on this
// machine; <advice>".
void require_memory(double bytes, const std::string& what, const std::string& advice);

// What a training allocates, as its trainer estimates it: its weights trained with Adam
// (each with a gradient, two moments, and a gradient per chunk), and batches of `windows`
// windows of `frames` frames, each frame keeping `bytes_per_frame` of activations for the
// backward pass.
struct TrainingPlan {
  std::string who;             // "[train cleaner]"
  std::string network;         // "2 x LSTM(128) over 102 inputs"
  double parameters = 0;
  int chunks = 1;
  std::int64_t windows = 0;    // the largest batch's (--batch, or fewer when the data has fewer)
  std::int64_t frames = 0;     // its windows' length
  std::string window;          // how that length was asked for: "--window 2 s", "--frames 200"
  double bytes_per_frame = 0;
};
// Fails naming --hidden and --layers when the network alone cannot fit, else --batch with the
// largest that fits beside it.
void require_training_fits(const TrainingPlan& plan);

}  // namespace mograd
