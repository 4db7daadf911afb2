#pragma once
// Reverse-mode differentiation over the recorded graph.
//
// One pass: an iterative depth-first search from the outputs gives a topological order
// (no recursion, so arbitrarily long unrolled sequences are fine); nodes then run in
// reverse order, each once, with the gradients of a Var used several times summed first.
#include <optional>
#include <vector>

#include "autograd/var.h"

namespace mograd {

struct BackwardOptions {
  // Keep the graph (inputs and saved state of every node) for another backward pass.
  bool retain_graph = false;
  // Record the backward pass itself, so the gradients can be differentiated again.
  bool create_graph = false;
};

// Accumulates d(root)/d(leaf) into leaf.grad() for every leaf that requires grad.
// `grad_output` is required when root is not a scalar.
void backward(const Var& root, const Var& grad_output = Var(), BackwardOptions options = {});

struct GradOptions {
  bool create_graph = false;
  // Defaults to create_graph, as gradients that will be differentiated again need the graph.
  std::optional<bool> retain_graph = std::nullopt;
  // Return an undefined Var (instead of failing) for inputs the outputs do not depend on.
  bool allow_unused = false;
};

// d(Σ_i <grad_outputs[i], outputs[i]>)/d(inputs[j]) for each j, without touching .grad().
// Inputs may be leaves or intermediate Vars. grad_outputs may be empty when every output is
// a scalar.
std::vector<Var> grad(const std::vector<Var>& outputs, const std::vector<Var>& inputs,
                      const std::vector<Var>& grad_outputs = {}, GradOptions options = {});

}  // namespace mograd
