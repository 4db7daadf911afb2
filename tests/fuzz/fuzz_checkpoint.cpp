// libFuzzer target: the checkpoint loader (train/io/checkpoint.h) on well-formed HDF5 files
// whose content the fuzzer chooses (fuzz_h5.h says why the bytes are not the file itself),
// and what a resume does with it (replay.h, replay_checkpoint). The file starts as a small cleaner's real
// checkpoint (format, version, model, step, epoch, config, weights and optimizer state with
// their counts, the generator's state) and the fuzzer changes any part of it.
// A mograd::Error is the expected outcome for a bad file; anything else (a crash, UB, a
// leak, a huge allocation from a declared size, another exception type) is a bug.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "tests/fuzz/fuzz_h5.h"
#include "tests/fuzz/replay.h"

namespace {

struct Reference {
  std::map<std::string, std::string> config;
  mograd::StateDict weights, optimizer;
};

// A small cleaner's real state: what a valid checkpoint holds.
const Reference& reference() {
  static const Reference r = [] {
    mograd::CleanerConfig c;
    c.channels = {"jawOpen", "eyeBlinkLeft"};
    c.layers = 1;
    c.hidden = 3;
    c.order = 1;
    Reference out;
    c.write_to(out.config);
    mograd::Generator gen(1);
    mograd::Cleaner model(c, gen);
    out.weights = model.state_dict();
    mograd::Adam adam(model.named_parameters());
    out.optimizer = adam.state_dict();
    return out;
  }();
  return r;
}

void write_state(mograd::fuzz::H5Writer& w, const std::string& group, const mograd::StateDict& state) {
  std::int64_t count = 0;
  for (const auto& [name, t] : state) {
    if (w.chance(3)) continue;  // an entry missing
    std::vector<hsize_t> shape(t.shape().begin(), t.shape().end());
    w.numbers(group + "/" + w.text(name, 3), shape, t.dtype() == mograd::Dtype::f32 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE,
              0.1);
    ++count;
  }
  if (w.chance(3)) w.numbers(group + "/unexpected", {2}, H5T_NATIVE_FLOAT);
  w.int_attr("/", group.substr(1) + "_count", count);
}

void write_file(mograd::fuzz::H5Writer& w) {
  FuzzedDataProvider& in = w.in();
  const Reference& ref = reference();
  w.string_attr("/", "format", "mograd.checkpoint");
  w.int_attr("/", "version", 1);
  w.string_attr("/", "model", w.chance(90) ? "cleaner" : "regressor");
  w.int_attr("/", "step", 10);
  w.int_attr("/", "epoch", 1);
  if (!w.chance(5)) {
    w.group("/config");
    for (const auto& [key, value] : ref.config) {
      // Numbers as text: small edits, huge or negative values, a list of names grown long.
      std::string v = value;
      if (w.chance(10)) {
        switch (in.ConsumeIntegralInRange<int>(0, 4)) {
          case 0: v = std::to_string(in.ConsumeIntegral<std::int32_t>()); break;
          case 1: v = std::to_string(in.ConsumeIntegralInRange<int>(1, 70000)); break;
          case 2: v = std::to_string(w.number(0.5)); break;
          case 3: for (int i = in.ConsumeIntegralInRange<int>(1, 40); i > 0; --i) v += ",c" + std::to_string(i); break;
          default: v = in.ConsumeRandomLengthString(16);
        }
      }
      if (!w.chance(3)) w.string_attr("/config", w.text(key, 2), v);
    }
  }
  if (!w.chance(3)) write_state(w, "/weights", ref.weights);
  if (!w.chance(3)) write_state(w, "/optimizer", ref.optimizer);
  if (!w.chance(10)) w.ints("/rng", {1, 2, 3, 4, 0, in.ConsumeIntegralInRange<std::int64_t>(0, 2)});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const mograd::fuzz::TempPath path("checkpoint");
  reference();  // built once, outside any input's allocations
  FuzzedDataProvider in(data, size);
  {
    mograd::fuzz::H5Writer w(in, path.str());
    if (!w.ok()) return 0;
    write_file(w);
  }
  // A mograd::Error is fine, anything else a bug. MOGRAD_FUZZ_PRINT=1 prints each input's outcome.
  const std::string error = mograd::fuzz::replay_checkpoint(path.str());
  static const bool print = std::getenv("MOGRAD_FUZZ_PRINT") != nullptr;
  if (print) std::fprintf(stderr, "outcome: %s\n", error.empty() ? "(accepted)" : error.c_str());
  return 0;
}
