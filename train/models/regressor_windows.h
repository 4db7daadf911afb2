#pragma once
// The training data of one face group in ch. 5: windows of control curves (train-set mean
// subtracted) and of the group's target weights, cut once from the clean tracks, plus the
// salt-and-pepper noise of stage 2 and the 0.95 / 0.05 train / validation split.
#include <cstdint>
#include <vector>

#include "autograd/var.h"
#include "tensor/random.h"
#include "train/models/editing_layout.h"

namespace mograd {

struct GroupWindows {
  Tensor controls;  // [N, L, N_cp] float32, mean subtracted
  Tensor targets;   // [N, L, N_out] float32
  Tensor valid;     // [N, L, 1] 1 on real frames, 0 on padding; undefined when no window is padded
  std::int64_t size() const { return controls.defined() ? controls.size(0) : 0; }
  // The windows at `indices` (a batch), copied.
  GroupWindows select(const std::vector<std::int64_t>& indices) const;
};

// Windows of `length` frames, consecutive ones overlapping by `overlap` (train/data/windows.h).
// A sequence shorter than a window is one window padded as make_batch pads (its last frame
// repeated, controls and targets alike), which is how EditingSystem::animate runs a take on
// networks of a length multiple: the padding is what the convolutions see past a short
// take's end in use too. Adapting the window instead would put windows of other lengths in
// a batch, or batches of single short windows whose BatchNorm statistics are a few frames'.
// The padding is left out of every loss (window_mse); BatchNorm's statistics do see it, a
// few repeated frames among a batch's thousands.
GroupWindows cut_group_windows(const EditingLayout& layout, const GroupLayout& group, const std::vector<Sequence>& sequences,
                               std::int64_t length, double overlap);

// The MSE over the real frames of `valid` (undefined: all of them, mse_loss), for outputs at
// the windows' frame rate or at a coarser one (Holden's code, T / 2 frames: a code frame is
// real when the first frame it pools is).
Var window_mse(const Var& prediction, const Var& target, const Tensor& valid);

// Each control value is, with probability p, replaced by its control's train-set minimum
// (pepper) or maximum (salt), half and half: ch. 5.2.4's "around 20 % of the control
// parameter inputs". Values are mean subtracted, as the windows' are.
Tensor salt_and_pepper(const Tensor& controls, const EditingLayout& layout, const GroupLayout& group, double p, Generator& gen);

// Whole sequences (not windows, whose overlap would leak frames across the split) drawn at
// random: round((1 − train_share) · n) of them, at least one, go to validation.
struct SequenceSplit {
  std::vector<Sequence> train, val;
};
SequenceSplit split_train_val(const std::vector<Sequence>& sequences, double train_share, Generator& gen);

}  // namespace mograd
