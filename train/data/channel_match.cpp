#include "train/data/channel_match.h"

#include <algorithm>
#include <fmt/format.h>

#include "tensor/error.h"

namespace mograd {

void require_same_channels(const std::vector<std::string>& model_channels, const std::string& model_path,
                           const std::vector<std::string>& data_channels, const std::string& data_path,
                           const std::string& model_what) {
  if (model_channels == data_channels) return;
  const std::size_t n = std::min(model_channels.size(), data_channels.size());
  const std::size_t i = static_cast<std::size_t>(
      std::mismatch(model_channels.begin(), model_channels.begin() + n, data_channels.begin()).first -
      model_channels.begin());
  const std::string where =
      i < n ? fmt::format("channel {} is '{}' in {}, '{}' in {}", i + 1, model_channels[i], model_path, data_channels[i],
                          data_path)
            : fmt::format("the first {} agree", n);
  fail("{}: {}'s {} channels are not {}'s {} channels (same names in the same order): {}", model_path, model_what,
       model_channels.size(), data_path, data_channels.size(), where);
}

}  // namespace mograd
