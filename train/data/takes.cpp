#include "train/data/takes.h"

#include <cctype>
#include <filesystem>
#include <fmt/format.h>

#include "tensor/error.h"
#include "train/data/csv.h"
#include "train/data/dataset_io.h"

namespace mograd {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_hdf5(const std::string& path) {
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  return ext == ".h5" || ext == ".hdf5";
}

}  // namespace

std::vector<Sequence> read_takes(const std::string& path, const std::vector<std::string>& channels, double fps) {
  if (!is_hdf5(path)) {
    CsvImportOptions options;
    options.fps = fps;
    return {import_csv(path, channels, options).sequence};
  }
  const Dataset ds = read_dataset(path);
  std::vector<std::int64_t> column(channels.size(), -1);
  bool any = false;
  for (std::size_t c = 0; c < channels.size(); ++c)
    for (std::size_t k = 0; k < ds.channels.size(); ++k)
      if (lower(ds.channels[k]) == lower(channels[c])) column[c] = static_cast<std::int64_t>(k), any = true;
  if (!any) fail("{}: none of its channels is one of the {} expected ({})", path, channels.size(), fmt::join(channels, ", "));
  std::vector<Sequence> takes;
  const std::int64_t C = static_cast<std::int64_t>(channels.size()), K = static_cast<std::int64_t>(ds.channels.size());
  for (const Sequence& s : ds.sequences) {
    Sequence take;
    take.id = s.id;
    take.subject = s.subject;
    take.fps = s.fps;
    take.time = s.time;
    take.clean = Tensor::zeros({s.frames(), C});
    const float* src = s.clean.data<float>();
    float* dst = take.clean.data<float>();
    for (std::int64_t t = 0; t < s.frames(); ++t)
      for (std::int64_t c = 0; c < C; ++c)
        if (column[c] >= 0) dst[t * C + c] = src[t * K + column[c]];
    takes.push_back(std::move(take));
  }
  return takes;
}

}  // namespace mograd
