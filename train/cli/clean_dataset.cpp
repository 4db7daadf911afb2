#include "train/cli/clean_dataset.h"

#include <map>

#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/data/csv_rows.h"
#include "train/data/windows.h"

namespace mograd {

void clean_dataset(Cleaner& model, Dataset& ds, const std::string& where, WeightFormat format, int slices, bool raw) {
  std::map<std::string, std::int64_t> column;
  for (std::size_t c = 0; c < ds.channels.size(); ++c) column[csv_lower(ds.channels[c])] = static_cast<std::int64_t>(c);
  std::vector<std::int64_t> source;  // per model channel, its column in the dataset
  std::vector<std::string> missing;
  for (const std::string& name : model.config().channels) {
    auto it = column.find(csv_lower(name));
    if (it == column.end())
      missing.push_back(name);
    else
      source.push_back(it->second);
  }
  if (!missing.empty())
    fail("[clean] {}: the model needs {} channel{} that the dataset lacks: {} (it has {})", where, missing.size(),
         missing.size() == 1 ? "" : "s", csv_join(missing), csv_join(ds.channels, 6));

  const auto M = static_cast<std::int64_t>(source.size());
  for (Sequence& s : ds.sequences) {
    const Tensor input = s.noisy.defined() ? s.noisy : s.clean;
    const std::int64_t T = input.shape()[0], C = input.shape()[1];
    Tensor cleaned = model.clean(index_select(input, 1, source), frame_deltas(s), format, slices);
    if (!raw) clip_to_weight_range({cleaned.data<float>(), static_cast<std::size_t>(cleaned.numel())});
    Tensor out = input.clone();
    const float* from = cleaned.data<float>();
    float* to = out.data<float>();
    for (std::int64_t t = 0; t < T; ++t)
      for (std::int64_t m = 0; m < M; ++m) to[t * C + source[m]] = from[t * M + m];
    s.noisy = input;
    s.clean = out;
  }
}

}  // namespace mograd
