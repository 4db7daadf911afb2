#pragma once
// Learning-rate schedules, PyTorch's semantics, stepped once per epoch. Each holds a
// reference to its optimizer (which must outlive it) and changes the optimizer's lr; the
// lr itself is checkpointed with the optimizer, the schedule's counters with the schedule:
// state_dict() gives them as rank-0 float64 tensors under its own prefix ("step_lr.",
// "plateau."), so both dicts can be stored side by side.
#include <cstdint>

#include "optim/optimizer.h"

namespace mograd {

// lr × gamma every step_size epochs (PyTorch's chainable StepLR: the lr in the optimizer
// at that moment is multiplied, so a change made by someone else is kept).
class StepLR {
 public:
  StepLR(Optimizer& optimizer, std::int64_t step_size, double gamma = 0.1);
  // Ends an epoch: epoch count + 1, then lr × gamma if it is a multiple of step_size.
  void step();
  std::int64_t last_epoch() const { return last_epoch_; }

  StateDict state_dict() const;  // step_lr.last_epoch
  void load_state_dict(const StateDict& state);

 private:
  Optimizer& optimizer_;
  std::int64_t step_size_;
  double gamma_;
  std::int64_t last_epoch_ = 0;
};

enum class PlateauMode { min, max };
enum class ThresholdMode { rel, abs };

struct PlateauOptions {
  PlateauMode mode = PlateauMode::min;
  double factor = 0.1;         // new lr = max(lr · factor, min_lr)
  std::int64_t patience = 10;  // non-improving epochs tolerated; the next one reduces
  double threshold = 1e-4;     // "improving": below best · (1 − threshold) (rel, min mode)
  ThresholdMode threshold_mode = ThresholdMode::rel;
  std::int64_t cooldown = 0;   // epochs after a reduction during which bad epochs are not counted
  double min_lr = 0.0;
  double eps = 1e-8;           // reductions smaller than this are skipped
};

// PyTorch's ReduceLROnPlateau: the lr is multiplied by `factor` when the metric has not
// improved for more than `patience` epochs — with patience 5, on the 6th consecutive
// non-improving epoch, and then the count starts again. (Keras' ReduceLROnPlateau reduces
// on the patience-th one: Keras patience p is patience p − 1 here.)
// The ch. 5 setting, "lr × 0.95 after 5 epochs without validation improvement":
// PlateauOptions{.factor = 0.95, .patience = 5}.
class ReduceLROnPlateau {
 public:
  explicit ReduceLROnPlateau(Optimizer& optimizer, PlateauOptions options = {});
  // Ends an epoch with its validation metric. Returns whether the lr was reduced.
  bool step(double metric);

  double best() const { return best_; }
  std::int64_t num_bad_epochs() const { return num_bad_epochs_; }
  std::int64_t cooldown_counter() const { return cooldown_counter_; }
  std::int64_t last_epoch() const { return last_epoch_; }
  const PlateauOptions& options() const { return options_; }

  // plateau.best, plateau.num_bad_epochs, plateau.cooldown_counter, plateau.last_epoch
  StateDict state_dict() const;
  void load_state_dict(const StateDict& state);

 private:
  bool is_better(double a, double best) const;

  Optimizer& optimizer_;
  PlateauOptions options_;
  double best_;
  std::int64_t num_bad_epochs_ = 0;
  std::int64_t cooldown_counter_ = 0;
  std::int64_t last_epoch_ = 0;
};

}  // namespace mograd
