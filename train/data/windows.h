#pragma once
// Training windows over sequences, batches of them, seeded shuffling, splits and
// resampling.
//
// A window is `length` consecutive frames of one sequence; consecutive windows of a
// sequence start `hop = round(length * (1 − overlap))` frames apart (ch. 5: 64 frames,
// overlap 0.75, hop 16). make_windows makes only whole windows: a sequence shorter than
// `length` gives none, and a tail shorter than a hop past the last window is not covered.
// make_padded_windows adds one window at frame 0 for each shorter sequence, which make_batch
// pads (the models that train on fixed-length windows use it, so short takes are not lost).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tensor/random.h"
#include "train/data/sequence.h"

namespace mograd {

struct Window {
  std::size_t sequence = 0;  // index into the sequence list the windows were made from
  std::int64_t start = 0;    // first frame
  bool operator==(const Window&) const = default;
};

// hop = max(1, round(length * (1 − overlap))); overlap in [0, 1).
std::int64_t window_hop(std::int64_t length, double overlap);

// All windows of `length` frames over `sequences`, sequence by sequence, in frame order.
std::vector<Window> make_windows(const std::vector<Sequence>& sequences, std::int64_t length, double overlap);

// make_windows's windows, plus {i, 0} for every sequence i of 1 … length − 1 frames, in
// sequence order. Without short sequences the windows are make_windows's, in its order.
std::vector<Window> make_padded_windows(const std::vector<Sequence>& sequences, std::int64_t length, double overlap);

// The window's real frames: `length`, or fewer when it runs past its sequence's end.
std::int64_t real_frames(const std::vector<Sequence>& sequences, const Window& window, std::int64_t length);

// The sequence frame that frame k of a window shows: start + k, or the last real frame
// (`real` = real_frames) past the sequence's end.
std::int64_t padded_frame(const Window& window, std::int64_t k, std::int64_t real);

// [B, T, 1] 1 on the windows' real frames and 0 on their padding (T = length); undefined
// when no window is padded, so that unpadded data takes the losses' unmasked path.
Tensor real_frame_mask(const std::vector<Sequence>& sequences, std::span<const Window> windows, std::int64_t length);

// Fisher–Yates with `gen`: the same seed gives the same order everywhere.
void shuffle_windows(std::vector<Window>& windows, Generator& gen);

// Per-frame time steps Δt[n] = t[n+1] − t[n], the last one repeating the one before
// ([T] float64; a single frame gets 1/fps, or 0 without fps).
Tensor frame_deltas(const Sequence& sequence);

// One batch of windows as [B, T, …] float32 tensors (B = windows.size(), T = length).
// A track is undefined when any sequence of the batch lacks it.
// A window at frame 0 of a sequence shorter than `length` is padded: its frames past the
// end repeat the last real frame (every track, Δt and viseme alike), as EditingSystem::animate
// pads a take to its networks' length multiple, and `valid` marks the real frames. The
// padding is only a well-defined filler: the models exclude it from their losses (`valid`).
struct Batch {
  Tensor clean;    // [B, T, C]
  Tensor noisy;    // [B, T, C]
  Tensor dt;       // [B, T, 1] seconds between a frame and the next
  Tensor visemes;  // [B, T] class index per frame (as float32)
  Tensor valid;    // [B, T, 1] 1 on real frames, 0 on padding; undefined when no window is padded
  std::vector<Window> windows;
};

Batch make_batch(const std::vector<Sequence>& sequences, std::span<const Window> windows, std::int64_t length);

// The windows cut into batches of `batch_size` (the last one smaller unless drop_last).
std::vector<std::span<const Window>> batch_ranges(const std::vector<Window>& windows, std::size_t batch_size,
                                                  bool drop_last = false);

// Sequences whose attribute split is `split` ("train", "val" or "test").
std::vector<Sequence> select_split(const std::vector<Sequence>& sequences, const std::string& split);

// The distinct subjects, sorted.
std::vector<std::string> subjects(const std::vector<Sequence>& sequences);

// Leave-one-subject-out: `train` holds every other subject's sequences, `test` subject's.
struct SubjectSplit {
  std::vector<Sequence> train, test;
};
SubjectSplit leave_one_subject_out(const std::vector<Sequence>& sequences, const std::string& subject);

// The sequence on a uniform grid t0 + k / fps (k = 0 … while ≤ the last time stamp):
// clean and noisy by linear interpolation between the neighbouring frames, visemes from the
// nearest frame. The result has time stamps and attribute fps = `fps`.
Sequence resample(const Sequence& sequence, double fps);

}  // namespace mograd
