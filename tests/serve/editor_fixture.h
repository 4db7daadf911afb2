#pragma once
// The files `mograd serve` is started with in the tests, the browser test and the benchmark:
// a simulated take of the built-in rig, an editing model laid out on it (untrained: the
// editor's plumbing and its speed do not depend on what the weights learned), inpainting
// GANs (of any guidance) and a cleaner, both small and untrained (the cleaner with a constant
// correction, so that cleaning changes something).
#include <string>

#include "tensor/random.h"
#include "train/data/dataset_io.h"
#include "train/face/simulator.h"
#include "train/io/checkpoint.h"
#include "train/models/cleaner.h"
#include "train/models/editing_system.h"
#include "train/models/inpaint_gan.h"

namespace mograd::test {

inline Sequence simulated_take(std::int64_t frames, std::uint64_t seed = 11) {
  Generator gen(seed);
  synth::SequenceSpec spec;
  spec.id = "take";
  spec.subject = "s0";
  spec.split = "test";
  spec.group = "performance";
  spec.sentences = 0;
  spec.frames = frames;
  spec.fps = 30;
  return synth::simulate_sequence(standard_rig(), synth::sample_subject_style(gen), spec, gen.next_u64());
}

inline void write_take_dataset(const std::string& path, const Sequence& take) {
  const Rig rig = standard_rig();
  Dataset ds;
  ds.channels = rig.channel_names();
  ds.rig = rig.to_data();
  ds.sequences.push_back(take);
  write_dataset(path, ds);
}

// widths {32, 64, 128} is EditingConfig's default, the size the thesis's timing is for.
inline void write_editing_model(const std::string& path, const Sequence& take, std::vector<std::int64_t> widths) {
  Generator gen(3);
  EditingConfig config;
  config.widths = std::move(widths);
  EditingSystem system(make_editing_layout(standard_rig(), {take}), config, gen);
  save_checkpoint(path, system.checkpoint());
}

inline StateDict with_prefix(const StateDict& state, const std::string& prefix) {
  StateDict out;
  for (const auto& [name, t] : state) out[prefix + name] = t;
  return out;
}

// An untrained GAN of `config`, with the loss settings a `mograd train inpaint` run records.
inline void write_gan(const std::string& path, const InpaintConfig& config, std::uint64_t seed) {
  Generator gen(seed);
  InpaintGenerator g(config, gen);
  InpaintDiscriminator d(config, gen);
  Checkpoint c;
  c.model = "inpaint";
  config.write_to(c.config);
  for (const auto& [k, v] : std::map<std::string, std::string>{{"inpaint.loss", "wgan"}, {"inpaint.alpha_gt", "1"},
                                                              {"inpaint.alpha_on", "erased"}, {"inpaint.w_adv", "1"},
                                                              {"inpaint.w_feat", "1"}, {"inpaint.w_dis", "1"},
                                                              {"inpaint.w_gp", "10"}})
    c.config[k] = v;
  c.weights = with_prefix(g.state_dict(), "gen.");
  for (const auto& [k, v] : with_prefix(d.state_dict(), "disc.")) c.weights[k] = v;
  save_checkpoint(path, c);
}

// A small one over the built-in rig's channels, filling with `guide`.
inline void write_gan(const std::string& path, InpaintGuide guide = InpaintGuide::none) {
  InpaintConfig config;
  config.channels = standard_rig().channel_names();
  config.guide = guide;
  config.frames = 32;
  config.layers = 1;
  config.hidden = 16;
  write_gan(path, config, 5);
}

inline void write_cleaner(const std::string& path) {
  Generator gen(6);
  CleanerConfig config;
  config.channels = standard_rig().channel_names();
  config.layers = 1;
  config.hidden = 16;
  Cleaner model(config, gen);
  Checkpoint c;
  c.model = "cleaner";
  config.write_to(c.config);
  c.weights = model.state_dict();
  // An untrained cleaner returns its input exactly (its output layer starts at zero); a
  // constant correction makes what it does visible: every channel drifts up by about
  // τ · 0.5 = 0.1 from the first frame on.
  c.weights["out.bias"] = Tensor::full({config.num_channels()}, 0.5);
  save_checkpoint(path, c);
}

}  // namespace mograd::test
