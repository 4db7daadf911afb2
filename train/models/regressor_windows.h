#pragma once
// The training data of one face group in ch. 5: windows of control curves (train-set mean
// subtracted) and of the group's target weights, cut once from the clean tracks, plus the
// salt-and-pepper noise of stage 2 and the 0.95 / 0.05 train / validation split.
#include <cstdint>
#include <vector>

#include "tensor/random.h"
#include "train/models/editing_layout.h"

namespace mograd {

struct GroupWindows {
  Tensor controls;  // [N, L, N_cp] float32, mean subtracted
  Tensor targets;   // [N, L, N_out] float32
  std::int64_t size() const { return controls.defined() ? controls.size(0) : 0; }
  // The windows at `indices` (a batch), copied.
  GroupWindows select(const std::vector<std::int64_t>& indices) const;
};

// Windows of `length` frames, consecutive ones overlapping by `overlap` (train/data/windows.h).
// Sequences shorter than a window give none.
GroupWindows cut_group_windows(const EditingLayout& layout, const GroupLayout& group, const std::vector<Sequence>& sequences,
                               std::int64_t length, double overlap);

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
