#pragma once
// The non-recurrent baselines of the thesis's Table 4.2 (§4.3.3, "Comparison with non
// recurrent learning methods"): a fully connected net (FC, here) and gradient-boosted trees
// (GBT, train/models/gbt.h). Neither feeds its own estimates back; at each frame n it
// estimates the K = 4 derivatives of the clean signal from the input's derivatives at n and
// n−1 and the input's current state, and the animation is rebuilt by a blend that leans on
// the input so that errors cannot accumulate.
//
// Causal: everything at frame n uses frames ≤ n. Per channel c, with the noisy input x_i and
// backward differences divided by the real time step (frame_deltas, train/data/windows.h),
//   x^(0) = x_i,   x^(k)[n] = (x^(k−1)[n] − x^(k−1)[n−1]) / Δt[n−1],   x^(k)[0] = 0
// (frames before the start repeat frame 0), the features of frame n are
//   x_i[n],  x^(k)[n] (k = 1..K),  x^(k)[n−1] (k = 1..K; frame −1 repeats frame 0).
// The targets (L_der) are the clean track's forward derivatives,
//   x_gt^(k)[n] = (x_gt^(k−1)[n+1] − x_gt^(k−1)[n]) / Δt[n],   x_gt^(k)[T−1] = 0
// (frames after the end repeat the last one).
//
// The blend (the thesis's X_r recursion; only its level 0 reaches the output):
//   X_r[0] = x_i[0],   X_r[n+1] = α (X_r[n] + Δt[n] · X̂^(1)[n]) + (1 − α) x_i[n+1]
// with α = 0.9 for FC and 0.97 for GBT. "+ clip" is clip_unit on the result.
//
// Training data: every training sequence, itself and resampled at twice and at half its
// frame rate (the thesis's ×2 up- and down-sampling). Features and targets are standardised
// per column with statistics of the training rows (order-4 derivatives of noisy data reach
// 10^8 while levels stay in [0, 1]); the statistics are kept with the model.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tensor/random.h"
#include "train/data/sequence.h"

namespace mograd {

inline constexpr std::int64_t kBaselineOrder = 4;                           // K
inline constexpr std::int64_t kFeaturesPerChannel = 1 + 2 * kBaselineOrder;  // 9

// [T, C·(1+2K)] float32 from the noisy track, channel-major: channel c's columns start at
// c·(1+2K) and hold  0: x_i[n],  k: x^(k)[n],  K + k: x^(k)[n−1]  (k = 1..K).
Tensor nonrecurrent_features(const Sequence& sequence);
// [T, C·K] float32 from the clean track: column c·K + k − 1 holds x_gt^(k)[n].
Tensor nonrecurrent_targets(const Sequence& sequence);

// The blend above: noisy [T, C] float32, first derivatives X̂^(1) [T, C], dt [T] float64
// (frame_deltas) → X_r [T, C] float32, unclipped.
Tensor blend_first_derivative(const Tensor& noisy, const Tensor& first_derivative, const Tensor& dt, double alpha);
// Every value clamped to [0, 1] (blendshape weights' range): the thesis's "+ Clip".
Tensor clip_unit(const Tensor& x);

// Each sequence, followed by itself resampled at 2·fps and at fps/2 (resample, windows.h).
std::vector<Sequence> augment_by_resampling(const std::vector<Sequence>& sequences);

// Per-column mean and standard deviation ([F] float32 each). A column that never varies
// gets std 1, so standardising it gives zeros instead of a division by zero.
struct ColumnStats {
  Tensor mean, std;
  // Accumulated in double (sum and sum of squares): the columns are derivatives with means
  // near 0 or levels in [0, 1], far from where that formula loses precision.
  static ColumnStats fit(const Tensor& rows);  // rows [N, F] float32
  void standardize(Tensor& rows) const;        // in place: (x − mean) / std
  void destandardize(Tensor& rows) const;      // in place: x · std + mean
};

// Training rows: a uniform sample, without replacement, of at most `budget` of the rows that
// `make_rows` builds from each sequence in turn, in order (selection sampling, Knuth's
// Algorithm S: one pass, only the kept rows in memory). `rows_per_frame`: how many rows a
// frame gives (1 for FC, C for GBT's per-channel rows), so the total is known up front.
struct RowSample {
  Tensor x, y;  // [N, F] and [N, G] float32, N = min(budget, total rows)
};
using RowMaker = std::function<void(const Sequence&, Tensor& x, Tensor& y)>;  // fills [R, F], [R, G]
RowSample sample_rows(const std::vector<Sequence>& sequences, std::int64_t rows_per_frame, std::int64_t budget,
                      Generator& gen, const RowMaker& make_rows);

// Checks that every sequence has a noisy track and the same channel count; returns it.
std::int64_t check_baseline_sequences(const std::vector<Sequence>& sequences, const char* who);

// Reported after every epoch (FC) or boosting round (GBT).
struct BaselineProgress {
  std::int64_t step = 0, steps = 0;  // epochs or rounds done, and planned
  double train_loss = 0.0;           // L_der, standardised targets (FC: the epoch's mean)
  double val_loss = 0.0;             // the same on the validation rows
  bool best = false;                 // the lowest val_loss so far (the weights kept)
  double seconds = 0.0;              // since train() began, data preparation included
};
using BaselineProgressFn = std::function<void(const BaselineProgress&)>;

struct FcOptions {
  std::int64_t hidden = 256;              // units per hidden layer
  std::int64_t hidden_layers = 2;         // Linear + ELU each
  double lr = 1e-3;                       // Adam
  std::int64_t batch = 256;               // frames per minibatch
  std::int64_t epochs = 4;
  std::int64_t max_train_rows = 400'000;  // frames sampled from the augmented training set
  std::int64_t max_val_rows = 50'000;     // frames sampled from the validation set
  double alpha = 0.9;                     // the blend's α_r
  std::uint64_t seed = 1;                 // initialisation, row sampling, shuffling
};

class FcNet;  // the MLP with its standardisation buffers (nonrecurrent.cpp)

// FC: an MLP from a frame's C·(1+2K) standardised features to its C·K standardised target
// derivatives, trained with Adam on MSE (L_der), keeping the epoch with the lowest
// validation loss.
class FcBaseline {
 public:
  // `train` and `val` need noisy and clean tracks; `val` is used as it is (no augmentation).
  static FcBaseline train(const std::vector<Sequence>& train, const std::vector<Sequence>& val,
                          const FcOptions& options = {}, const BaselineProgressFn& progress = {});

  // X̂^(1) [T, C]: the estimated first derivatives of the clean track (physical units).
  Tensor first_derivatives(const Sequence& sequence) const;
  // X_r [T, C] from the sequence's noisy track, unclipped.
  Tensor clean(const Sequence& sequence) const;
  double alpha() const { return alpha_; }

  // A mograd checkpoint (train/io/checkpoint.h), model "fc_baseline": the weights and the
  // statistics as buffers, the sizes and α in the config.
  void save(const std::string& path) const;
  static FcBaseline load(const std::string& path);

  FcBaseline(FcBaseline&&) noexcept;
  FcBaseline& operator=(FcBaseline&&) noexcept;
  ~FcBaseline();

 private:
  FcBaseline(std::unique_ptr<FcNet> net, double alpha);
  std::unique_ptr<FcNet> net_;
  double alpha_;
};

}  // namespace mograd
