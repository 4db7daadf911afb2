#pragma once
// Optimizer: the common part of SGD, Adam and AdamW (optim/sgd.h, optim/adam.h).
//
// An optimizer holds a list of named parameters (usually module.named_parameters()), one
// learning rate (schedules change it through set_lr; no parameter groups), and per
// parameter: its state buffers (momentum, moment estimates; the parameter's shape and
// dtype, allocated as zeros up front) and the number of updates it has received.
//
// step() updates every parameter that requires grad and has a gradient; the others
// (frozen sub-modules, parameters the loss did not reach) are left alone, state and step
// count included, as PyTorch does for parameters whose .grad is None. Updates are in place
// on the parameters' own storage, record no graph, run in the parameter's dtype (float32
// and float64 alike), and are elementwise only, so they give the same bits at any thread
// count.
//
// No file I/O here: state_dict() exposes the state as named tensors, and whoever owns the
// checkpoint file writes and reads them. Names, with <kind> = "sgd", "adam" or "adamw":
//   <kind>.lr                  rank-0 float64  the current learning rate
//   <kind>.steps               rank-0 float64  calls to step() so far
//   <kind>.step.<param>        rank-0 float64  updates applied to that parameter
//   <kind>.<buffer>.<param>    the parameter's shape and dtype, e.g. adam.exp_avg.enc.w
// Hyperparameters other than lr (betas, momentum, ...) are the constructor's, not restored.
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "autograd/var.h"
#include "layers/module.h"

namespace mograd {

using NamedParameters = std::vector<std::pair<std::string, Var>>;

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  Optimizer(const Optimizer&) = delete;
  Optimizer& operator=(const Optimizer&) = delete;

  double lr() const { return lr_; }
  void set_lr(double lr);  // lr >= 0 and finite

  // One update of every parameter that requires grad and has a defined gradient. The
  // gradients are checked (shape and dtype) before any parameter is touched.
  void step();
  // Drops every parameter's gradient (it becomes undefined, as after construction).
  void zero_grad();

  std::int64_t steps() const { return steps_; }                 // calls to step()
  std::int64_t parameter_steps(const std::string& name) const;  // updates of one parameter
  const NamedParameters& parameters() const { return params_; }
  const std::string& kind() const { return kind_; }  // the state-dict prefix: "sgd", "adam", "adamw"

  // The entries listed above. Buffers share storage with the optimizer (as Module's state
  // dict shares the parameters'): clone them to keep a snapshot while training goes on.
  StateDict state_dict() const;
  // Copies a state_dict() back in. Every entry must be present with the same shape and
  // dtype and nothing else may be there; the buffers must hold finite values (and those a
  // subclass says are non-negative, no negative one), and no parameter may count more
  // updates than the optimizer made steps. The first mismatch is reported by name in a
  // mograd::Error and nothing is changed then: a saved state is only a file's word, and a
  // NaN moment would turn the first step's weights into NaN with finite gradients, past
  // every gradient check.
  void load_state_dict(const StateDict& state);

 protected:
  // `buffer_names`: the per-parameter state tensors the subclass needs, in the order
  // update() receives them (no dots in the names).
  Optimizer(std::string kind, NamedParameters params, double lr, std::vector<std::string> buffer_names);

  // Updates one parameter in place. `param` shares the parameter's storage, `grad` has
  // its shape and dtype, `buffers` are its state tensors and `step` counts its updates
  // including this one (1 on the first).
  virtual void update(Tensor& param, const Tensor& grad, std::span<Tensor> buffers, std::int64_t step) = 0;
  // Whether buffer `b` (an index into buffer_names) can only hold values >= 0, as a running
  // mean of squares: a negative one loaded from a file is refused (its square root is NaN).
  virtual bool buffer_is_non_negative(std::size_t /*b*/) const { return false; }

 private:
  // Fails naming the entry of `state` unless its values are finite (and >= 0 when asked).
  void check_buffer(const std::string& name, const StateDict& state, bool non_negative) const;

  std::string kind_;
  NamedParameters params_;
  std::vector<std::string> buffer_names_;
  std::vector<std::vector<Tensor>> buffers_;  // [parameter][buffer]
  std::vector<std::int64_t> param_steps_;
  double lr_;
  std::int64_t steps_ = 0;
};

// --- helpers for state dicts of scalars (optimizers and schedules) -----------------------

// A rank-0 float64 tensor holding `value`.
Tensor state_scalar(double value);
// The value of a rank-0 float64 entry (after check_state_dict).
double read_state_scalar(const StateDict& state, const std::string& name);
// A counter entry: fails naming the entry unless it holds a non-negative integer.
std::int64_t read_state_count(const StateDict& state, const std::string& name, const char* who);
// Checks that `given` has exactly the names of `expected`, each with the same shape and
// dtype; throws "[who] load_state_dict: ..." naming the first mismatch (in name order:
// missing or mismatched entries first, then unexpected ones).
void check_state_dict(const char* who, const StateDict& expected, const StateDict& given);

}  // namespace mograd
