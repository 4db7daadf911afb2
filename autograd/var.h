#pragma once
// Var: a tensor in the recorded graph.
//
// Define-by-run: every differentiable op on Vars computes its value at once and, when
// gradients are enabled and some input requires them, records a Node that holds its inputs
// and knows its backward. A Var with no Node is a leaf (a parameter or an input) or a
// constant. Copies of a Var share one identity (like shared_ptr).
#include <memory>

#include "tensor/tensor.h"

namespace mograd {

class Node;
struct VarImpl;

class Var {
 public:
  Var() = default;  // undefined
  explicit Var(Tensor value, bool requires_grad = false);

  bool defined() const { return impl_ != nullptr; }
  const Tensor& value() const;
  const Shape& shape() const { return value().shape(); }
  Dtype dtype() const { return value().dtype(); }
  int rank() const { return value().rank(); }
  std::int64_t numel() const { return value().numel(); }
  std::int64_t size(int axis) const { return value().size(axis); }
  double item() const { return value().item(); }

  bool requires_grad() const;
  // Leaves only: mark (or unmark) this Var as one whose gradient backward() accumulates.
  Var& set_requires_grad(bool on);
  bool is_leaf() const;
  // The node that produced this Var (null for leaves and constants).
  const std::shared_ptr<Node>& grad_fn() const;

  // Gradient accumulated by backward() (undefined until then, or after zero_grad()).
  const Var& grad() const;
  void zero_grad();
  // Leaves only: adds g (same shape and dtype as the value) into .grad(), as backward()
  // would. How gradients computed on another leaf reach this one (a data-parallel
  // replica's, train/loop/data_parallel.h).
  void accumulate_grad(const Tensor& g);
  // Leaves only: .grad() replaced by itself times `factor` (gradient clipping).
  void scale_grad(double factor);
  // Leaves only: the value becomes `t` (same shape and dtype), its storage shared, so that
  // an update of either is seen by both: a data-parallel replica's parameters alias the
  // model's this way (Module::alias_state_of).
  void share_value(const Tensor& t);

  // The same value, cut from the graph.
  Var detach() const { return Var(value()); }

  VarImpl* impl() const { return impl_.get(); }
  bool same(const Var& other) const { return impl_ == other.impl_; }
  // No other Var handle shares this one's identity.
  bool sole_handle() const { return impl_ && impl_.use_count() == 1; }

 private:
  friend class Node;
  friend Var make_result(Tensor value, std::shared_ptr<Node> node);
  friend Var share(VarImpl* impl);
  std::shared_ptr<VarImpl> impl_;
};

struct VarImpl : std::enable_shared_from_this<VarImpl> {
  Tensor value;
  std::shared_ptr<Node> grad_fn;
  Var grad;
  bool requires_grad = false;
  // Scratch of the backward pass that last visited this Var (see engine.cpp).
  std::uint64_t visit_epoch = 0;
  std::int64_t order = -1;
  std::int64_t target = -1;

  explicit VarImpl(Tensor v, bool rg) : value(std::move(v)), requires_grad(rg) {}
  // Releases long chains of nodes iteratively: a recursive release of a 100 000-op graph
  // would overflow the call stack.
  ~VarImpl();
};

// A Var produced by `node` (used by op implementations).
Var make_result(Tensor value, std::shared_ptr<Node> node);
// Another handle on a live VarImpl (used by the engine).
Var share(VarImpl* impl);

// --- gradient mode -------------------------------------------------------------------
bool grad_enabled();

// Sets whether ops record the graph, for the lifetime of the guard (thread-local).
class GradModeGuard {
 public:
  explicit GradModeGuard(bool enabled);
  ~GradModeGuard();
  GradModeGuard(const GradModeGuard&) = delete;
  GradModeGuard& operator=(const GradModeGuard&) = delete;

 private:
  bool previous_;
};

// No graph is recorded inside its scope: evaluation, optimizer steps, metrics.
class NoGradGuard : public GradModeGuard {
 public:
  NoGradGuard() : GradModeGuard(false) {}
};

}  // namespace mograd
