#include "train/cli/unseen_model.h"

#include <algorithm>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "tensor/error.h"
#include "train/io/checkpoint_config.h"

namespace mograd {

void require_held_out(const Checkpoint& file, const std::string& path, const std::vector<Sequence>& takes,
                      const std::string& data_path, const std::string& purpose) {
  // An empty entry: trained with --holdout none.
  const bool none = config_value(file.config, "heldout", path).empty();
  const std::vector<std::string> heldout = none ? std::vector<std::string>{} : config_list(file.config, "heldout", path);
  for (const Sequence& s : takes)
    if (std::find(heldout.begin(), heldout.end(), s.subject) == heldout.end())
      fail("{}: trained on subject '{}' of the takes of {} it would be scored on (it held out {}); {}", path, s.subject,
           data_path, heldout.empty() ? "none" : fmt::format("{}", fmt::join(heldout, ", ")), purpose);
}

}  // namespace mograd
