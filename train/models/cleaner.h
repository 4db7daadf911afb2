#pragma once
// The real-time cleaner of chapter 4: noisy motion capture in, clean animation out, one
// frame at a time, at any frame rate.
//
// Frame-rate independence (eq. 4.1): the network works on derivatives divided by the real
// time step Δt[n] = t[n+1] − t[n], never on frame indices. At step n (0 ≤ n < T−1) it has
//   x̂[n]            the estimate at frame n (x̂[0] = x_i[0], the first input frame)
//   x̂^(k)[n−1]      its own previous derivative estimates, k = 1..K (zeros at n = 0)
//   u^(k)[n+1]      the input's causal derivatives at frame n+1: u^(0) = x_i[n+1],
//                   u^(k)[n+1] = (u^(k−1)[n+1] − u^(k−1)[n]) / Δt[n]
// and predicts x̂^(k)[n], k = 1..K; the estimate is integrated and fed back (the "loop"):
//   x̂[n+1] = x̂[n] + Δt[n] · x̂^(1)[n].
// The corrective input (eq. 4.2) measures how far the estimate is from the input:
//   x_c^(k)[n] = (u^(k−1)[n+1] − e^(k−1)) / Δt[n],   e^(0) = x̂[n], e^(k) = x̂^(k)[n−1]
// (for K = 1, the thesis's setting, x_c = (x_i[n+1] − x̂[n]) / Δt[n] exactly; for k ≥ 2 the
// seed's x̂^(k−1)[n] is not known yet when x̂^(k)[n] is predicted, so its latest value,
// x̂^(k−1)[n−1], stands in).
//
// What the network reads per step, by variant (the ablations of Fig. 4.7):
//   full                    x̂[n], x̂^(1..K)[n−1], x_c^(1..K)[n]          M·(1 + 2K)
//   no_loop                 x_c^(1..K)[n]        (the estimate enters only through x_c)
//   no_corrective           x̂[n], x̂^(1..K)[n−1], u^(0..K)[n+1]          (eq. 4.1 inputs)
//   no_loop_no_corrective   u^(0..K)[n+1]        (open loop: integrates blindly)
// Each feature is standardised ((f − mean) / std, statistics from the training data, see
// fit_normalisation) so that inputs in [0, 1] and derivatives of tens per second meet the
// LSTM on the same scale; the dense output is multiplied by a per-channel std for the same
// reason (the ground truth derivatives' for the anchored output, the identity signal's for
// the derivative output, whose start passes that signal through). Both are buffers, saved
// with the weights.
//
// Output. The thesis's form (CleanerOutput::derivative, the default): the dense output is the
// derivative estimate itself, x̂^(k)[n] = σ ⊙ dense(h). mograd's anchored form
// (CleanerOutput::anchored, `--output anchored`, measured beside it): the input's own
// derivatives plus a learned correction c = σ ⊙ dense(h),
//   x̂^(1)[n] = u^(1)[n+1] − λ(Δt[n]) · (x̂[n] − x_i[n]) + c^(1),   λ(Δt) = (1 − e^(−Δt/τ)) / Δt
//   x̂^(k)[n] = u^(k)[n+1] + c^(k),  k ≥ 2
// so that the offset o = x̂ − x_i evolves as o[n+1] = e^(−Δt/τ) o[n] + Δt c^(1)[n]: a
// correction builds an offset from the input (a blink the tracker flattened regains its
// depth) that decays with time constant τ (offset_decay_s) unless the network sustains it.
// Why the anchored form: frame-rate independent (the decay is exact for any Δt, the correction is a
// rate of the size of the motion's own speed), bounded (|o| ≤ τ·max|c|: no drift however long
// the take), and it starts from the identity — the dense layer starts at zero, so an
// untrained cleaner of any variant returns its input exactly and training learns the
// correction, not the identity. (A residual on x_c alone would reset x̂ to x_i every frame
// and need corrections growing with the frame rate; one on u alone lets the offset drift.)
//
// Network: `layers` LSTM cells of `hidden` units (the thesis's; or GRU cells, `--cell gru`,
// mograd's option, layers/gru_cell.h), a residual connection between the input and
// the output of every cell (§4.2.1, after Martinez et al. 2017); the first cell's input is the
// M·(1+2K) features, not `hidden` wide, so its residual goes through a learned projection
// (mograd's reading: the thesis does not say how it matched the sizes; checkpoints from
// before it have no residual on the first cell). Dropout on each cell's output before the
// residual is added (training only), and a dense layer to the K·M derivatives. Cells, not a
// whole-sequence LSTM: the loop feeds each step's output into the next step's input.
//
// The derivative output (the thesis's form, the default) starts from the input too:
// start_from_the_input() sets the projection and the dense layer so that the untrained
// network's derivative is its identity signal (x_c^(k) for the corrective variants, which
// returns the input; u^(k) for the others, which integrates the input's own derivatives),
// plus what the untrained cells add. The linear path from x_c to the output is a
// proportional feedback that extrapolates: an estimate that drifts away from the input meets
// a correction that grows with the distance, where a network that learned x_c only through
// its cells saturates (trained from zero, the thesis's form drifted on long takes:
// docs/cleaner.md).
#include <algorithm>
#include <cstdint>
#include <map>
#include <span>
#include <memory>
#include <string>
#include <vector>

#include "layers/linear.h"
#include "layers/gru_cell.h"
#include "layers/lstm_cell.h"
#include "layers/module.h"
#include "tensor/packed_gemv.h"
#include "tensor/random.h"
#include "train/data/sequence.h"

namespace mograd {

enum class CleanerVariant { full, no_loop, no_corrective, no_loop_no_corrective };
const char* cleaner_variant_name(CleanerVariant v);  // "full", "no_loop", ...
bool has_loop(CleanerVariant v);        // the estimate and its derivatives are inputs
bool has_corrective(CleanerVariant v);  // x_c replaces u^(0..K) (eq. 4.2)
CleanerVariant parse_cleaner_variant(const std::string& name);

// What the dense output is (see the header): the derivative estimate x̂^(k)[n] itself, as the
// thesis has it, or the anchored residual above (the input's derivatives, a decaying offset
// and a learned correction: mograd's form, kept to be measured beside the thesis's).
enum class CleanerOutput { derivative, anchored };
const char* cleaner_output_name(CleanerOutput o);  // "derivative", "anchored"
CleanerOutput parse_cleaner_output(const std::string& name);

struct CleanerConfig {
  std::vector<std::string> channels;  // the M blendshapes, in the order of the data
  std::int64_t layers = 2;
  std::int64_t hidden = 128;
  std::int64_t order = 1;  // K
  double dropout = 0.3;
  CleanerVariant variant = CleanerVariant::full;
  double offset_decay_s = 0.2;  // τ of the output residual (see above)
  CleanerOutput output = CleanerOutput::derivative;
  bool first_cell_residual = true;  // the projected residual around the first cell (above)
  RecurrentCellKind cell = RecurrentCellKind::lstm;

  std::int64_t num_channels() const { return static_cast<std::int64_t>(channels.size()); }
  std::int64_t input_features() const;  // per step, by variant (table above)
  // The first cell's residual needs a projection: it is on and the sizes differ.
  bool projects_first_residual() const { return first_cell_residual && input_features() != hidden; }
  // Checkpoint config entries (cleaner.*) and back; a missing or bad entry names the key.
  void write_to(std::map<std::string, std::string>& config) const;
  static CleanerConfig read_from(const std::map<std::string, std::string>& config, const std::string& path);
  // The variant's name, "+ anchored output" added for mograd's output form: a row name in
  // the ablation table.
  std::string form_name() const;
};

// One cell's state [B, H]: h, and c for an LSTM (undefined for a GRU); undefined is zeros.
struct CleanerCellState {
  Var h, c;
};

// The recurrent state between steps, batch B (all [B, M] unless noted).
struct CleanerState {
  Var estimate;                       // x̂[n]
  std::vector<Var> estimate_derivs;   // x̂^(k)[n−1], k = 1..K
  std::vector<Var> input_levels;      // u^(k)[n], k = 0..K−1
  std::vector<CleanerCellState> cells;  // per layer
};

class Cleaner : public Module {
 public:
  Cleaner(CleanerConfig config, Generator& gen);

  const CleanerConfig& config() const { return config_; }
  std::string describe() const override;

  // Standardisation statistics from training sequences (their noisy and clean tracks):
  // the features are measured with the clean track standing in for the estimate (what the
  // estimate should be), the output scale is the clean derivatives' std per channel.
  void fit_normalisation(const std::vector<Sequence>& sequences);
  // The derivative output's starting point (the header), after fit_normalisation: the
  // projection and the dense layer pass the identity signal through. The anchored output
  // starts from its input with a zero dense layer already, and is left as it is.
  void start_from_the_input();

  // The state before the first frame of a batch: x̂[0] = first [B, M].
  CleanerState initial_state(const Var& first) const;
  // One step: the next input frame x_i[n+1] [B, M] and Δt[n] [B, 1] → x̂^(1..K)[n] as
  // [B, K·M] (k-major: columns k·M .. k·M + M − 1 hold order k + 1); advances `state` to
  // frame n+1. Differentiable (the loop included) when grad mode is on; dropout in
  // training mode draws from `dropout_gen`.
  Var step(CleanerState& state, const Var& next_input, const Var& dt);

  // A whole batch of windows: noisy [T, B, M] and dt [T, B, 1], time-major → the estimates
  // x̂[0..T−1] [T, B, M] and the derivatives x̂^(1..K)[0..T−2] [T−1, B, K·M].
  struct Output {
    Var estimate, derivatives;
  };
  Output forward(const Tensor& noisy, const Tensor& dt);

  // A whole sequence [T, M] with its per-frame Δt [T] (float64, frame_deltas) → [T, M]:
  // inference (no gradient, no dropout) through CleanerStream, frame by frame, so that a
  // file and a live stream give the same numbers. `format` bf16 streams bf16 weights;
  // `slices` splits each frame over that many threads (same numbers).
  Tensor clean(const Tensor& noisy, const Tensor& dt, WeightFormat format = WeightFormat::f32, int slices = 1);

  // What an inference engine (CleanerStream) reads of the network.
  RecurrentCell& cell(std::size_t layer) { return *cells_.at(layer); }
  Linear& output_layer() { return *output_; }
  Linear* first_residual_projection() { return input_projection_.get(); }  // null without one
  const Tensor& feature_mean() const { return *feature_mean_; }
  const Tensor& feature_inv_std() const { return *feature_inv_std_; }
  const Tensor& output_scale() const { return *output_scale_; }

  void set_dropout_generator(Generator& gen) { dropout_gen_ = &gen; }
  // Fused cells (the default) or composite ones (the reference the benchmarks compare with).
  void set_cell_impl(RecurrentImpl impl);

 private:
  // x_c^(1..K) (corrective variants) or u^(0..K) (the others), from u^(0..K).
  std::vector<Var> signal(const CleanerState& state, const std::vector<Var>& u, const Var& dt) const;
  // Where output j's identity signal sits in the features: x_c^(k) (corrective variants)
  // or u^(k) (the others), k = 1 + j / M.
  std::int64_t identity_feature(std::int64_t j) const;
  // The standardised network input: the loop's part (by variant) and the signal.
  Var features(const CleanerState& state, const std::vector<Var>& signal) const;
  // Cell `layer`'s step on x, whichever cell the config names.
  CleanerCellState advance_cell(std::size_t layer, const Var& x, const CleanerCellState& state);

  CleanerConfig config_;
  std::vector<std::shared_ptr<RecurrentCell>> cells_;  // LSTMCell or GRUCell, by config_.cell
  std::shared_ptr<Linear> output_, input_projection_;
  Tensor *feature_mean_, *feature_inv_std_, *output_scale_;
  Generator* dropout_gen_;
};

// What a cleaner's estimate is written as by `mograd clean` and `mograd live`: clipped to
// the blendshape weights' range [0, 1], what an animation tool takes (the default), or raw
// (--raw), the estimate itself, which the evaluation scores too (Table 4.2's "+ Clip" row).
inline void clip_to_weight_range(std::span<float> values) {
  for (float& v : values) v = std::clamp(v, 0.0f, 1.0f);
}

}  // namespace mograd
