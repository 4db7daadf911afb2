#pragma once
// Module: a node of the model tree. It owns named parameters (leaf Vars that require
// grad), named buffers (tensors that are state but not trained, e.g. BatchNorm's running
// statistics or spectral norm's u) and named sub-modules. Names are hierarchical:
// "gen.lstm.0.w_ih". Layers and optimizers do no file I/O: they expose their state as a
// StateDict, and whoever owns the files (train/) writes and reads it.
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "autograd/var.h"

namespace mograd {

// Name -> tensor, ordered by name so that serialisation is deterministic.
using StateDict = std::map<std::string, Tensor>;

class Module {
 public:
  virtual ~Module() = default;
  Module() = default;
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;

  // One line describing this module alone, e.g. "Linear(128 -> 34)".
  virtual std::string describe() const = 0;

  // Parameters and buffers of this module and all below it, depth first, in registration order.
  std::vector<std::pair<std::string, Var>> named_parameters() const;
  std::vector<Var> parameters() const;
  std::vector<std::pair<std::string, Tensor>> named_buffers() const;
  std::vector<std::pair<std::string, Module*>> named_children() const;

  // Training mode (batch statistics, dropout, power iteration) vs evaluation mode.
  void train(bool on = true);
  void eval() { train(false); }
  bool is_training() const { return training_; }

  // Freezing: marks every parameter below as (not) requiring grad. Buffers keep updating
  // in training mode: a frozen BatchNorm still tracks its statistics.
  void requires_grad(bool on);
  void zero_grad();

  std::int64_t parameter_count() const;
  // The tree with each module's description and parameter count.
  std::string summary() const;

  // Parameters' values and buffers, by hierarchical name (sharing storage, not copies).
  StateDict state_dict() const;
  // Copies every entry into this module's tensors. Every name must exist on both sides with
  // the same shape and dtype; the first mismatch is reported, and nothing is copied then.
  void load_state_dict(const StateDict& state);
  // Makes every parameter value and buffer of this module share the storage of `source`'s
  // entry of the same name (the two trees must match in names, shapes and dtypes). The
  // parameters stay leaves of their own, with their own gradients: this module becomes a
  // replica that sees every update of `source` and records graphs independently of it.
  void alias_state_of(const Module& source);

 protected:
  // The references stay valid for the module's lifetime.
  Var& register_parameter(const std::string& name, Tensor value);
  Tensor& register_buffer(const std::string& name, Tensor value);
  template <class M> std::shared_ptr<M> register_module(const std::string& name, std::shared_ptr<M> module) {
    add_child(name, module);
    return module;
  }
  // Called by train(): lets a module react (nothing by default).
  virtual void on_mode_change() {}

 private:
  void add_child(const std::string& name, std::shared_ptr<Module> module);
  void check_new_name(const std::string& name) const;
  void summary_into(std::string& out, const std::string& name, int depth) const;

  bool training_ = true;
  // Registration order is the order people read (std::map would sort); a deque keeps the
  // references register_* hand out valid as more entries arrive.
  std::deque<std::pair<std::string, Var>> params_;
  std::deque<std::pair<std::string, Tensor>> buffers_;
  std::vector<std::pair<std::string, std::shared_ptr<Module>>> children_;
};

// A module with one input and one output, so that it can be chained (Sequential).
class UnaryModule : public Module {
 public:
  virtual Var forward(const Var& x) = 0;
  Var operator()(const Var& x) { return forward(x); }
};

}  // namespace mograd
