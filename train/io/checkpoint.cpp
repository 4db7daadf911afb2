#include "train/io/checkpoint.h"

#include <bit>
#include <cmath>

#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "train/io/hdf5_file.h"

namespace mograd {
namespace {

constexpr const char* kFormat = "mograd.checkpoint";
constexpr std::int64_t kVersion = 1;

void write_state(h5::File& f, const std::string& group, const StateDict& state) {
  f.write_attr("/", group.substr(1) + "_count", static_cast<std::int64_t>(state.size()));
  for (const auto& [name, t] : state) {
    if (name.find('/') != std::string::npos) fail("[checkpoint] state name '{}' may not contain '/'", name);
    f.write_tensor(group + "/" + name, t);
  }
}

// `finite`: the weights must be (a NaN there would only show as NaN outputs, or as a NaN
// loss blamed on the first batch); the optimizer's state may hold an infinite "best so far".
StateDict read_state(const h5::File& f, const std::string& group, bool finite) {
  StateDict state;
  if (!f.exists(group)) return state;
  for (const std::string& name : f.list(group)) {
    const Tensor t = f.read_tensor(group + "/" + name);
    if (finite && !all_finite(t)) {
      const auto [i, value] = first_non_finite(t);
      fail("{}: {}/{}: expected finite values, found {} at element {} of {}", f.path(), group, name, value, i, t.numel());
    }
    state[name] = t;
  }
  std::int64_t declared = f.read_int_attr("/", group.substr(1) + "_count");
  if (declared != static_cast<std::int64_t>(state.size()))
    fail("{}: {}: holds {} entries, the header declares {} (an incomplete file?)", f.path(), group, state.size(), declared);
  return state;
}

}  // namespace

void save_checkpoint(const std::string& path, const Checkpoint& c) {
  for (const auto& [name, t] : c.weights)
    if (const auto [i, value] = first_non_finite(t); i >= 0)
      fail("{}: not written: /weights/{} holds {} at element {} of {} (a model must be finite to be loaded again)",
           path, name, value, i, t.numel());
  h5::write_atomically(path, [&](h5::File& f) {
    f.write_attr("/", "format", std::string(kFormat));
    f.write_attr("/", "version", kVersion);
    f.write_attr("/", "model", c.model);
    f.write_attr("/", "step", c.step);
    f.write_attr("/", "epoch", c.epoch);
    f.create_group("/config");
    for (const auto& [key, value] : c.config) f.write_attr("/config", key, value);
    write_state(f, "/weights", c.weights);
    write_state(f, "/optimizer", c.optimizer);
    if (c.rng) {
      const GeneratorState& s = *c.rng;
      f.write_u64("/rng", {s.words[0], s.words[1], s.words[2], s.words[3], std::bit_cast<std::uint64_t>(s.spare_normal),
                           static_cast<std::uint64_t>(s.has_spare)});
    }
  });
}

Checkpoint load_checkpoint(const std::string& path, const std::string& expected_model) {
  h5::File f = h5::File::open(path);
  if (!f.has_attr("/", "format") || f.read_string_attr("/", "format") != kFormat)
    fail("{}: not a mograd checkpoint (expected the root attribute format = \"{}\")", path, kFormat);
  std::int64_t version = f.read_int_attr("/", "version");
  if (version != kVersion) fail("{}: checkpoint version {} is not supported (this mograd reads version {})", path, version, kVersion);
  Checkpoint c;
  c.model = f.read_string_attr("/", "model");
  if (!expected_model.empty() && c.model != expected_model)
    fail("{}: this checkpoint is a '{}' model, expected a '{}' model", path, c.model, expected_model);
  c.step = f.read_int_attr("/", "step");
  c.epoch = f.read_int_attr("/", "epoch");
  for (const auto& [name, value] : {std::pair{"step", c.step}, std::pair{"epoch", c.epoch}})
    if (value < 0) fail("{}: the root attribute '{}' holds {}, expected a count >= 0", path, name, value);
  if (f.exists("/config"))
    for (const std::string& key : f.attr_names("/config")) c.config[key] = f.read_string_attr("/config", key);
  c.weights = read_state(f, "/weights", true);
  c.optimizer = read_state(f, "/optimizer", false);
  if (f.exists("/rng")) {
    std::vector<std::uint64_t> w = f.read_u64("/rng");
    if (w.size() != 6) fail("{}: /rng: expected 6 values, found {}", path, w.size());
    GeneratorState s{};
    for (int i = 0; i < 4; ++i) s.words[i] = w[i];
    s.spare_normal = std::bit_cast<double>(w[4]);
    s.has_spare = w[5] != 0;
    // xoshiro256's one state it never leaves (every draw 0), a flag that is not one, and a
    // kept normal draw that is not a number would each resume a generator no run had.
    if (!(w[0] | w[1] | w[2] | w[3])) fail("{}: /rng: the generator's four words are all 0, expected any other state", path);
    if (w[5] > 1) fail("{}: /rng: value 5 (has a spare normal) is {}, expected 0 or 1", path, w[5]);
    if (s.has_spare && !std::isfinite(s.spare_normal))
      fail("{}: /rng: the spare normal draw (value 4) is {}, expected a finite number", path, s.spare_normal);
    c.rng = s;
  }
  return c;
}

void load_weights(Module& module, const Checkpoint& c, const std::string& path) {
  try {
    module.load_state_dict(c.weights);
  } catch (const Error& e) {
    fail("{}: {}", path, e.what());
  }
}

void load_optimizer_state(Optimizer& opt, const StateDict& state, const std::string& path, const std::string& prefix) {
  try {
    opt.load_state_dict(state);
  } catch (const Error& e) {
    fail("{}: /optimizer{}: {}", path, prefix.empty() ? "" : fmt::format(" (the entries '{}*')", prefix), e.what());
  }
}

void require_step_of(const Checkpoint& c, const Optimizer& opt, const std::string& path) {
  if (c.step != opt.steps())
    fail("{}: the root attribute 'step' holds {}, but /optimizer/{}.steps holds {}: expected the same count", path, c.step,
         opt.kind(), opt.steps());
}

std::size_t construction_budget(const Checkpoint& checkpoint) {
  std::size_t values = 0;
  for (const auto& [name, t] : checkpoint.weights) values += static_cast<std::size_t>(t.numel());
  return 4 * sizeof(double) * values + (std::size_t{64} << 20);
}

}  // namespace mograd
