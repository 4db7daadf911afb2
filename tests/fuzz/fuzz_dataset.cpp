// libFuzzer target: read_dataset (train/data/dataset_io.h) on well-formed HDF5 files whose
// content the fuzzer chooses (fuzz_h5.h says why the bytes are not the file itself): the
// format attributes, channel names, an optional rig and its distance table, and sequences
// with clean/noisy/time/visemes of fuzzed dtypes, shapes, declared sizes and values.
// A mograd::Error is the expected outcome for a bad file; anything else (a crash, UB, a
// leak, a huge allocation, another exception type) is a bug.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_h5.h"
#include "tests/fuzz/replay.h"

namespace {

const std::vector<std::string> kNames = {"jawOpen", "eyeBlinkLeft", "mouthClose", "browInnerUp", "JAWOPEN", ""};

void write_file(mograd::fuzz::H5Writer& w) {
  FuzzedDataProvider& in = w.in();
  w.string_attr("/", "format", mograd::kDatasetFormat);
  w.int_attr("/", "version", mograd::kDatasetVersion);

  const std::size_t channels = in.ConsumeIntegralInRange<std::size_t>(0, 4);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < channels; ++i)
    names.push_back(w.chance(10) ? kNames[in.ConsumeIntegralInRange<std::size_t>(0, kNames.size() - 1)] : kNames[i]);
  if (!w.chance(3)) w.strings("/channels", names);

  if (w.chance(40)) {
    const hsize_t v = in.ConsumeIntegralInRange<hsize_t>(1, 4);
    w.numbers("/rig/deltas", {channels, v, 3}, H5T_NATIVE_FLOAT, 0.1);
    if (!w.chance(20)) w.numbers("/rig/neutral", {v, 3}, H5T_NATIVE_FLOAT, 1.0);
    if (w.chance(60)) {
      const std::size_t rows = in.ConsumeIntegralInRange<std::size_t>(0, 3);
      std::vector<std::string> dnames, axes, roles;
      std::vector<std::int64_t> va, vb;
      for (std::size_t i = 0; i < rows; ++i) {
        dnames.push_back("d" + std::to_string(i));
        axes.push_back(w.text("y"));
        roles.push_back(w.chance(50) ? "loss" : w.text("control"));
        va.push_back(in.ConsumeIntegralInRange<std::int64_t>(-1, static_cast<std::int64_t>(v)));
        vb.push_back(in.ConsumeIntegralInRange<std::int64_t>(0, static_cast<std::int64_t>(v) - 1));
      }
      for (const char* col : {"name", "axis", "role"})
        if (!w.chance(5)) w.strings(std::string("/rig/distances/") + col, col[0] == 'n' ? dnames : col[0] == 'a' ? axes : roles);
      if (!w.chance(5)) w.ints("/rig/distances/vertex_a", va);
      if (!w.chance(5)) w.ints("/rig/distances/vertex_b", vb);
    }
  }

  if (w.chance(3)) return;  // no /sequences
  w.group("/sequences");
  const int count = in.ConsumeIntegralInRange<int>(0, 3);
  for (int k = 0; k < count; ++k) {
    const std::string id = w.text("take" + std::to_string(k), 5);
    if (id.empty() || id.find('/') != std::string::npos || id == "." || id == "..") continue;
    const std::string obj = "/sequences/" + id;
    const hsize_t t = in.ConsumeIntegralInRange<hsize_t>(0, 12);
    if (w.chance(3)) {  // a dataset where a group belongs
      w.numbers(obj, {t, channels}, H5T_NATIVE_FLOAT);
      continue;
    }
    w.group(obj);
    if (!w.chance(3)) w.numbers(obj + "/clean", {t, channels}, H5T_NATIVE_FLOAT);
    if (w.chance(50)) w.numbers(obj + "/noisy", {t, channels}, H5T_NATIVE_FLOAT);
    if (w.chance(70)) w.numbers(obj + "/time", {t}, H5T_NATIVE_DOUBLE, 1.0 / 60);
    if (w.chance(30)) {
      std::vector<std::int64_t> visemes(t);
      for (auto& x : visemes) x = in.ConsumeIntegralInRange<std::int64_t>(0, 17);
      w.ints(obj + "/visemes", visemes);
    }
    if (w.chance(60)) w.double_attr(obj, "fps", 60.0);
    if (w.chance(60)) w.string_attr(obj, "subject", "s1");
    if (w.chance(60)) w.string_attr(obj, "split", "train");
    if (w.chance(40)) w.string_attr(obj, "group", "speech");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const mograd::fuzz::TempPath path("dataset");
  FuzzedDataProvider in(data, size);
  {
    mograd::fuzz::H5Writer w(in, path.str());
    if (!w.ok()) return 0;
    write_file(w);
  }
  // A mograd::Error is fine, anything else a bug. MOGRAD_FUZZ_PRINT=1 prints each input's outcome.
  const std::string error = mograd::fuzz::replay_dataset(path.str());
  static const bool print = std::getenv("MOGRAD_FUZZ_PRINT") != nullptr;
  if (print) std::fprintf(stderr, "outcome: %s\n", error.empty() ? "(accepted)" : error.c_str());
  return 0;
}
