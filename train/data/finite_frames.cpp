#include "train/data/finite_frames.h"

#include <cmath>
#include <fmt/format.h>

#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

std::string at_frame(double value, std::int64_t frame, std::int64_t channel, const std::vector<std::string>& channels) {
  if (channel < 0) return fmt::format("{} at frame {}", value, frame);
  const bool named = channel < static_cast<std::int64_t>(channels.size());
  return fmt::format("{} at frame {}, channel {}{}", value, frame, channel,
                     named ? fmt::format(" ({})", channels[static_cast<std::size_t>(channel)]) : "");
}

}  // namespace

std::string first_non_finite_frame(const Tensor& values, const std::vector<std::string>& channels) {
  const auto [i, value] = first_non_finite(values);
  if (i < 0) return "";
  if (values.rank() != 2) return at_frame(value, i, -1, channels);
  const std::int64_t C = values.shape()[1];
  return at_frame(value, i / C, i % C, channels);
}

std::string first_non_finite_in_frame(std::span<const float> values, const std::vector<std::string>& channels,
                                      std::int64_t frame) {
  for (std::size_t c = 0; c < values.size(); ++c)
    if (!std::isfinite(values[c])) return at_frame(values[c], frame, static_cast<std::int64_t>(c), channels);
  return "";
}

}  // namespace mograd
