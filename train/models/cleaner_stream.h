#pragma once
// The cleaner live: one frame in, one cleaned frame out, causal and in constant memory
// (the state is the estimate, its derivatives and the LSTM cells — nothing grows with the
// length of the stream). The same computation as Cleaner::clean, frame by frame: feeding a
// whole sequence through step() gives Cleaner::clean's output.
#include <span>
#include <vector>

#include "train/models/cleaner.h"

namespace mograd {

class CleanerStream {
 public:
  // `model` must outlive the stream; it is put in evaluation mode.
  explicit CleanerStream(Cleaner& model);

  // The cleaned frame for `frame` (the model's channels, in its order). `dt` is the time
  // since the previous frame in seconds (finite, > 0); it is ignored on the first frame,
  // which is returned as it is (the estimate starts at the first capture). The returned
  // span stays valid until the next call.
  std::span<const float> step(std::span<const float> frame, double dt);
  // Forgets the past: the next frame starts a new take.
  void reset();
  std::int64_t frames() const { return frames_; }

 private:
  Cleaner& model_;
  CleanerState state_;
  Tensor input_, dt_;  // [1, M], [1, 1] reused every step
  std::vector<float> out_;
  std::int64_t frames_ = 0;
};

}  // namespace mograd
