#include "train/loop/memory_budget.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <sstream>

#include "tensor/error.h"

namespace mograd {
namespace {

constexpr std::uint64_t kFallbackBytes = std::uint64_t{8} << 30;

// "12 GiB", "36.5 MiB".
std::string gib(double bytes) {
  const double g = bytes / static_cast<double>(1ull << 30);
  return g >= 1 ? fmt::format("{:.3g} GiB", g) : fmt::format("{:.3g} MiB", g * 1024);
}

// MOGRAD_MAX_MEMORY=<bytes>[K|M|G] caps the bound below what the machine has: a share of a
// shared machine, and the tests' way to check a bound without needing its size.
std::optional<std::uint64_t> memory_cap() {
  const char* text = std::getenv("MOGRAD_MAX_MEMORY");
  if (!text) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  const std::string unit(end);
  const double scale = unit.empty() ? 1.0 : unit == "K" ? 1024.0 : unit == "M" ? 1048576.0 : unit == "G" ? 1073741824.0 : 0.0;
  if (end == text || !(v > 0) || !std::isfinite(v * scale) || scale == 0.0)
    fail("MOGRAD_MAX_MEMORY: expected a number of bytes > 0, optionally followed by K, M or G, got '{}'", text);
  return static_cast<std::uint64_t>(std::min(v * scale, 1.8e19));
}

std::uint64_t machine_available_bytes() {
  std::ifstream in("/proc/meminfo");
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::string key;
    std::uint64_t kib = 0;
    if (fields >> key >> kib && key == "MemAvailable:") return kib * 1024;
  }
  return kFallbackBytes;
}

}  // namespace

std::uint64_t available_memory_bytes() {
  const std::uint64_t machine = machine_available_bytes();
  const std::optional<std::uint64_t> cap = memory_cap();
  return cap ? std::min(machine, *cap) : machine;
}

namespace {

// "21.9 GiB are available", and where the bound came from when it is not the machine's.
std::string available_text(double available) {
  const bool capped = memory_cap() && *memory_cap() < machine_available_bytes();
  return fmt::format("{} are available{}", gib(available),
                     capped ? " (MOGRAD_MAX_MEMORY)" : "");
}

}  // namespace

void require_memory_for(const std::string& option, double value, double bytes_per_unit, const std::string& for_what,
                        double reserved) {
  const double available = static_cast<double>(available_memory_bytes());
  const double needed = value * bytes_per_unit;
  if (needed + reserved <= available) return;
  const double largest = std::floor((available - reserved) / bytes_per_unit);
  const std::string beside = reserved > 0 ? fmt::format(", beside {} for the model", gib(reserved)) : "";
  if (largest < 1)
    fail("{} {} cannot fit on this machine: even 1 would need {} for {}{}; {}", option, value, gib(bytes_per_unit),
         for_what, beside, available_text(available));
  fail("{} must be <= {:.0f} on this machine ({} would need {} for {}{}; {})", option, largest, value, gib(needed),
       for_what, beside, available_text(available));
}

void require_memory(double bytes, const std::string& what, const std::string& advice) {
  const double available = static_cast<double>(available_memory_bytes());
  if (bytes > available)
    fail("{} would need {}, and on this machine {}; {}", what, gib(bytes), available_text(available), advice);
}

void require_training_fits(const TrainingPlan& plan) {
  const double model_bytes = 4.0 * plan.parameters * (4.0 + std::max(plan.chunks, 1));
  require_memory(model_bytes, fmt::format("{} {}", plan.who, plan.network), "give a smaller --hidden or --layers");
  require_memory_for("--batch", static_cast<double>(plan.windows), static_cast<double>(plan.frames) * plan.bytes_per_frame,
                     fmt::format("batches of {}-frame windows ({}) through {}", plan.frames, plan.window, plan.network),
                     model_bytes);
}

}  // namespace mograd
