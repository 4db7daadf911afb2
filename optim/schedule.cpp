#include "optim/schedule.h"

#include <cmath>
#include <limits>

namespace mograd {

// --- StepLR ----------------------------------------------------------------------------

StepLR::StepLR(Optimizer& optimizer, std::int64_t step_size, double gamma)
    : optimizer_(optimizer), step_size_(step_size), gamma_(gamma) {
  if (step_size < 1) fail("[step_lr] invalid step_size {}: expected step_size >= 1", step_size);
  if (!std::isfinite(gamma) || gamma < 0) fail("[step_lr] invalid gamma {}: expected a finite gamma >= 0", gamma);
}

void StepLR::step() {
  ++last_epoch_;
  if (last_epoch_ % step_size_ == 0) optimizer_.set_lr(optimizer_.lr() * gamma_);
}

StateDict StepLR::state_dict() const { return {{"step_lr.last_epoch", state_scalar(static_cast<double>(last_epoch_))}}; }

void StepLR::load_state_dict(const StateDict& state) {
  check_state_dict("step_lr", state_dict(), state);
  last_epoch_ = read_state_count(state, "step_lr.last_epoch", "step_lr");
}

// --- ReduceLROnPlateau -----------------------------------------------------------------

ReduceLROnPlateau::ReduceLROnPlateau(Optimizer& optimizer, PlateauOptions options)
    : optimizer_(optimizer), options_(options) {
  const PlateauOptions& o = options_;
  if (!(o.factor >= 0 && o.factor < 1)) fail("[plateau] invalid factor {}: expected 0 <= factor < 1", o.factor);
  if (o.patience < 0) fail("[plateau] invalid patience {}: expected patience >= 0", o.patience);
  if (!std::isfinite(o.threshold) || o.threshold < 0) fail("[plateau] invalid threshold {}: expected threshold >= 0", o.threshold);
  if (o.cooldown < 0) fail("[plateau] invalid cooldown {}: expected cooldown >= 0", o.cooldown);
  if (!std::isfinite(o.min_lr) || o.min_lr < 0) fail("[plateau] invalid min_lr {}: expected min_lr >= 0", o.min_lr);
  if (!std::isfinite(o.eps) || o.eps < 0) fail("[plateau] invalid eps {}: expected eps >= 0", o.eps);
  const double inf = std::numeric_limits<double>::infinity();
  best_ = o.mode == PlateauMode::min ? inf : -inf;
}

bool ReduceLROnPlateau::is_better(double a, double best) const {
  const double t = options_.threshold;
  const bool rel = options_.threshold_mode == ThresholdMode::rel;
  if (options_.mode == PlateauMode::min) return rel ? a < best * (1.0 - t) : a < best - t;
  return rel ? a > best * (t + 1.0) : a > best + t;
}

bool ReduceLROnPlateau::step(double metric) {
  ++last_epoch_;
  if (is_better(metric, best_)) {  // NaN never improves
    best_ = metric;
    num_bad_epochs_ = 0;
  } else {
    ++num_bad_epochs_;
  }
  if (cooldown_counter_ > 0) {
    --cooldown_counter_;
    num_bad_epochs_ = 0;  // bad epochs in cooldown do not count
  }
  if (num_bad_epochs_ <= options_.patience) return false;
  cooldown_counter_ = options_.cooldown;
  num_bad_epochs_ = 0;
  const double old_lr = optimizer_.lr();
  const double new_lr = std::max(old_lr * options_.factor, options_.min_lr);
  if (old_lr - new_lr <= options_.eps) return false;
  optimizer_.set_lr(new_lr);
  return true;
}

StateDict ReduceLROnPlateau::state_dict() const {
  return {{"plateau.best", state_scalar(best_)},
          {"plateau.num_bad_epochs", state_scalar(static_cast<double>(num_bad_epochs_))},
          {"plateau.cooldown_counter", state_scalar(static_cast<double>(cooldown_counter_))},
          {"plateau.last_epoch", state_scalar(static_cast<double>(last_epoch_))}};
}

void ReduceLROnPlateau::load_state_dict(const StateDict& state) {
  check_state_dict("plateau", state_dict(), state);
  const double best = read_state_scalar(state, "plateau.best");
  if (std::isnan(best)) fail("[plateau] load_state_dict: 'plateau.best' is NaN");
  const std::int64_t bad = read_state_count(state, "plateau.num_bad_epochs", "plateau");
  const std::int64_t cooldown = read_state_count(state, "plateau.cooldown_counter", "plateau");
  const std::int64_t epoch = read_state_count(state, "plateau.last_epoch", "plateau");
  best_ = best;
  num_bad_epochs_ = bad;
  cooldown_counter_ = cooldown;
  last_epoch_ = epoch;
}

}  // namespace mograd
