#pragma once
// Whether a corpus is fit to test the thesis on (`mograd info --stats`): how far the noisy
// tracks are from the clean ones, how much of that the smoothing baselines remove, and
// whether blinks keep their depth.
#include <string>
#include <vector>

#include "train/data/sequence.h"

namespace mograd {

struct SmoothingResult {
  std::string method;  // "exp_0.3", "gauss_5", ...
  double mse = 0.0;    // of the smoothed noisy track against clean, over all noisy sequences
};

struct CorpusStats {
  double minutes = 0.0;
  std::int64_t frames = 0;
  std::int64_t noisy_sequences = 0;
  double noisy_mse = 0.0;                 // noisy vs clean, over sequences with a noisy track
  std::vector<SmoothingResult> smoothing;  // exponential γ ∈ {0.3, 0.5, 0.8}, Gaussian σ ∈ {1, 2, 5}
  SmoothingResult best;                    // the lowest of them
  // Blinks: rising crossings of 0.5 by eyeBlinkLeft in clean; depth = the peak inside each.
  double blinks_per_minute = 0.0;
  double blink_depth_clean = 0.0;
  double blink_depth_noisy = 0.0;  // the noisy track's peak over the same frames
  // Bilabials (M, B, P): the share of runs of M+B+P frames whose smallest middle lip gap
  // (the rig's lip_gap_mid) is under 0.1 cm — real contact — in clean and in noisy.
  std::int64_t bilabial_runs = 0;
  double bilabial_closure_clean = 0.0;
  double bilabial_closure_noisy = 0.0;
  std::vector<std::string> channels;
  std::vector<double> channel_min, channel_max;  // of the clean tracks
};

CorpusStats corpus_stats(const Dataset& dataset);

}  // namespace mograd
