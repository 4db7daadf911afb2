#pragma once
// Node: one recorded op. It holds its inputs and computes their gradients from the
// gradient of its output.
//
// Saved-value policy: a node keeps its inputs (as Vars) and whatever small state its
// backward reads (masks, indices, geometry); the engine hands it its own output at backward
// time, so ops whose derivative is written with their output (sigmoid, tanh, exp, sqrt)
// save nothing extra and create no reference cycle. After a backward without
// retain_graph, nodes are released: inputs and saved state dropped as soon as they are used.
#include <string>
#include <vector>

#include "autograd/var.h"

namespace mograd {

class DeferredOuterGrads;  // autograd/engine.cpp

// What a backward function receives.
struct GradContext {
  const Var& grad;                 // dL/d(output), same shape as the output
  const Var& output;               // the node's own output
  const std::vector<Var>& inputs;  // the node's inputs, in order
  const std::vector<char>& needs;  // needs[i]: is input i's gradient wanted
  // Set by backward() outside create_graph (null otherwise): see defer_outer.
  DeferredOuterGrads* deferred = nullptr;
  bool needs_grad(std::size_t i) const { return needs[i] != 0; }
  // Whether input i's gradient may be left as factors: it is wanted, and input i is a leaf
  // whose .grad this pass accumulates.
  bool can_defer(std::size_t i) const { return deferred && needs_grad(i) && inputs[i].is_leaf(); }
  // Input i's gradient is leftᵀ·right (left [K, M], right [K, N], the input [M, N]): the
  // engine keeps the factors and, after the pass, multiplies those of each leaf in one
  // product. A weight used at every step of a loop (the cleaner's cells) then costs one
  // product over all steps' rows rather than, per step, a product over a few rows and a sum
  // into the gradient. The backward returns an undefined gradient for input i.
  void defer_outer(std::size_t i, Tensor left, Tensor right) const;
};

class Node {
 public:
  Node(const char* name, std::vector<Var> inputs, bool higher_order)
      : name_(name), inputs_(std::move(inputs)), higher_order_(higher_order) {}
  virtual ~Node() = default;
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const char* name() const { return name_; }
  const std::vector<Var>& inputs() const { return inputs_; }
  // True when backward is written in differentiable Var ops (so gradients of gradients
  // exist); false for fused ops with a hand-written tensor backward.
  bool higher_order() const { return higher_order_; }
  bool released() const { return released_; }

  // One gradient per input (an undefined Var where not needed or zero). With
  // higher_order() false it is called in no-grad mode and must return constants.
  virtual std::vector<Var> backward(const GradContext& ctx) = 0;

  // Drops inputs and saved state; the node can no longer run backward.
  void release() {
    released_ = true;
    inputs_.clear();
    inputs_.shrink_to_fit();
    release_saved();
  }

 protected:
  virtual void release_saved() {}

 private:
  friend struct VarImpl;
  const char* name_;
  std::vector<Var> inputs_;
  bool higher_order_;
  bool released_ = false;
};

}  // namespace mograd
