#include "train/models/cleaner_stream.h"

#include <algorithm>
#include <cmath>

namespace mograd {

CleanerStream::CleanerStream(Cleaner& model)
    : model_(model),
      input_(Tensor::empty({1, model.config().num_channels()})),
      dt_(Tensor::empty({1, 1})),
      out_(static_cast<std::size_t>(model.config().num_channels())) {
  model_.eval();
}

void CleanerStream::reset() {
  state_ = {};
  frames_ = 0;
}

std::span<const float> CleanerStream::step(std::span<const float> frame, double dt) {
  const std::int64_t M = model_.config().num_channels();
  if (static_cast<std::int64_t>(frame.size()) != M)
    fail("[clean] a frame has {} values, the model {} channels", frame.size(), M);
  NoGradGuard no_grad;
  // A fresh input tensor each frame: the previous one is still referenced by the state
  // (the input's causal derivatives keep u^(0)).
  input_ = Tensor::empty({1, M});
  std::copy(frame.begin(), frame.end(), input_.data<float>());
  if (frames_ == 0) {
    state_ = model_.initial_state(Var(input_));
  } else {
    if (!(std::isfinite(dt) && dt > 0))
      fail("[clean] frame {}: the time step is {} s; expected time stamps that increase", frames_, dt);
    dt_.data<float>()[0] = static_cast<float>(dt);
    model_.step(state_, Var(input_), Var(dt_));
  }
  std::copy_n(state_.estimate.value().data<float>(), M, out_.begin());
  ++frames_;
  return out_;
}

}  // namespace mograd
