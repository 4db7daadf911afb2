#pragma once
// GBT: the gradient-boosted-trees baseline of the thesis's Table 4.2, on XGBoost's C API
// (Debian's libxgboost-dev). The set-up it shares with FC — causal features, the targets,
// the blend with α = 0.97, the ×2 resampling of the training set — is in nonrecurrent.h.
//
// Designed for the cost of the thesis corpus (~286 000 performance frames × 34 channels,
// ~25 M (frame, channel) pairs once augmented) on 2 threads: one model shared by every
// channel, over (frame, channel) rows, row-subsampled to a fixed budget (max_train_rows),
// trained with XGBoost's hist method. A row's features (kGbtFeatures = 13):
//   0 … 8   the channel's own features, as in nonrecurrent_features: x_i[n], x^(k)[n],
//           x^(k)[n−1], k = 1..4
//   9       the channel's index (trees split on it to specialise per channel)
//   10      Δt[n−1] in seconds (the frame rate: the noise in a difference grows with it)
//   11, 12  the mean over all channels of x^(1)[n] and of |x^(1)[n]| (the whole face
//           jumping at once: tracker spikes, occlusions)
// Target: k = 1 only by default, x_gt^(1)[n] of the row's channel — the only order the blend
// uses. XGBoost 1.7 grows one tree per output and round, so the thesis's K = 4 outputs
// (GbtOptions::targets = 4) multiply the training's work by the outputs for no better first
// derivative (on the thesis preset, test-set error of X̂^(1) 1.258 against 1.253).
// Targets are standardised per order with the training rows' statistics; features are not,
// since trees only compare a feature with thresholds.
//
// Early stopping on the validation rows' L_der keeps the best round's trees. Deterministic
// for the same seed and thread count. XGBoost runs on mograd's thread count (num_threads(),
// read at every call that trains or predicts), on the same OpenMP runtime as mograd.
//
// The file is XGBoost's JSON model, with mograd's metadata (format "mograd.gbt_baseline",
// version, sizes, α, the target statistics) in its string attributes; written atomically.
// A model is not safe to use from two threads at once.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "train/models/nonrecurrent.h"

namespace mograd {

inline constexpr std::int64_t kGbtFeatures = kFeaturesPerChannel + 4;

// The rows of a sequence, [T·C, kGbtFeatures] float32, row n·C + c (layout above).
Tensor gbt_features(const Sequence& sequence);

struct GbtOptions {
  std::int64_t targets = 1;                 // derivative orders fitted: 1 or kBaselineOrder
  std::int64_t max_train_rows = 1'500'000;  // (frame, channel) rows from the augmented training set
  std::int64_t max_val_rows = 200'000;      // from the validation set
  std::int64_t rounds = 300;                // at most
  std::int64_t early_stopping_rounds = 20;  // stop after this many rounds without a better val loss
  std::int64_t max_depth = 8;
  double eta = 0.1;
  double subsample = 0.8;         // rows per tree
  double min_child_weight = 50;   // rows per leaf, at least (squared error: hessian 1)
  double lambda = 1.0;            // L2 on leaf values
  std::int64_t max_bin = 256;
  double alpha = 0.97;            // the blend's α_r
  std::uint64_t seed = 1;         // row sampling and XGBoost's own
};

// Frees an XGBoost booster handle (BoosterHandle is a void*).
struct BoosterFree {
  void operator()(void* booster) const noexcept;
};

class GbtBaseline {
 public:
  // `train` and `val` need noisy and clean tracks; `val` is used as it is (no augmentation).
  static GbtBaseline train(const std::vector<Sequence>& train, const std::vector<Sequence>& val,
                           const GbtOptions& options = {}, const BaselineProgressFn& progress = {});

  // X̂^(1) [T, C]: the estimated first derivatives of the clean track (physical units).
  Tensor first_derivatives(const Sequence& sequence) const;
  // X_r [T, C] from the sequence's noisy track, unclipped.
  Tensor clean(const Sequence& sequence) const;
  double alpha() const { return alpha_; }
  std::int64_t targets() const { return targets_; }
  std::int64_t rounds() const;  // boosting rounds kept

  void save(const std::string& path) const;
  // Fails naming `path` when it is missing, not XGBoost's JSON, or not a GbtBaseline's.
  static GbtBaseline load(const std::string& path);

 private:
  using Booster = std::unique_ptr<void, BoosterFree>;
  GbtBaseline(Booster booster, std::int64_t channels, std::int64_t targets, double alpha, ColumnStats target_stats);

  Booster booster_;
  std::int64_t channels_, targets_;
  double alpha_;
  ColumnStats target_stats_;  // [targets]
};

}  // namespace mograd
