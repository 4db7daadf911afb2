#pragma once
// Small corpora from the simulator (train/face/simulator.h) for the model tests: every
// subject gets its own style, every take its own seed, and `describe` says what each take
// is (id, subject, split, group, frame rate, length).
#include <functional>

#include "train/face/simulator.h"

namespace mograd::test {

inline Dataset simulated_corpus(int subjects, int takes,
                                const std::function<void(int subject, int take, synth::SequenceSpec&)>& describe,
                                std::uint64_t seed = 5) {
  const Rig rig = standard_rig();
  Dataset ds;
  ds.channels = rig.channel_names();
  ds.rig = rig.to_data();
  Generator gen(seed);
  for (int s = 0; s < subjects; ++s) {
    const synth::SubjectStyle style = synth::sample_subject_style(gen);
    for (int k = 0; k < takes; ++k) {
      synth::SequenceSpec spec;
      describe(s, k, spec);
      ds.sequences.push_back(synth::simulate_sequence(rig, style, spec, gen.next_u64()));
    }
  }
  return ds;
}

}  // namespace mograd::test
