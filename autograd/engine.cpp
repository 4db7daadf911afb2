#include "autograd/engine.h"

#include <atomic>
#include <fmt/format.h>

#include "autograd/node.h"
#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

std::uint64_t next_epoch() {
  static std::atomic<std::uint64_t> epoch{0};
  return ++epoch;
}

struct Frame {
  VarImpl* var;
  std::size_t next_input;
};

// The pass's working memory, kept per thread between passes: a training step runs a
// backward pass each iteration, and re-growing these vectors every time costs more than
// the bookkeeping they hold.
struct Workspace {
  std::vector<std::shared_ptr<VarImpl>> order;
  std::vector<Frame> stack;
  std::vector<char> needed, needs;
  std::vector<Var> slots;
  bool busy = false;
};

// The thread's workspace, or a fresh one when a pass is already running on this thread
// (a backward function that itself differentiates).
class WorkspaceLease {
 public:
  WorkspaceLease() {
    thread_local Workspace shared;
    if (!shared.busy) {
      ws_ = &shared;
      ws_->busy = true;
    } else {
      own_ = std::make_unique<Workspace>();
      ws_ = own_.get();
    }
  }
  ~WorkspaceLease() {
    ws_->order.clear();
    ws_->stack.clear();
    ws_->slots.clear();
    ws_->busy = false;
  }
  Workspace& operator*() { return *ws_; }

 private:
  Workspace* ws_;
  std::unique_ptr<Workspace> own_;
};

// Post-order of the Vars with a grad_fn reachable from the roots; each gets its index in
// `order` and visit_epoch = epoch. The order owns them: releasing a node during the pass
// drops its inputs, which would otherwise free Vars still waiting for their turn.
void topological_order(const std::vector<Var>& roots, std::uint64_t epoch, std::vector<std::shared_ptr<VarImpl>>& order,
                       std::vector<Frame>& stack) {
  for (const Var& r : roots) {
    VarImpl* v = r.impl();
    if (!v->grad_fn || v->visit_epoch == epoch) continue;
    v->visit_epoch = epoch;
    stack.push_back({v, 0});
    while (!stack.empty()) {
      Frame& f = stack.back();
      const Node& node = *f.var->grad_fn;
      if (node.released())
        fail("[backward] the graph through '{}' was already released by an earlier backward; pass retain_graph to it",
             node.name());
      if (f.next_input < node.inputs().size()) {
        VarImpl* in = node.inputs()[f.next_input++].impl();
        if (in && in->grad_fn && in->visit_epoch != epoch) {
          in->visit_epoch = epoch;
          stack.push_back({in, 0});
        }
        continue;
      }
      f.var->order = static_cast<std::int64_t>(order.size());
      order.push_back(f.var->shared_from_this());
      stack.pop_back();
    }
  }
}

// Sums g into slot. In place when no graph is involved and nothing else can see the slot's
// tensor (one Var handle, one owner of its buffer): a recurrent layer's weight gradient
// collects one term per time step, and a fresh buffer per term cost an allocation and one
// more pass over memory each time.
void accumulate(Var& slot, Var g) {
  if (!slot.defined()) {
    slot = std::move(g);
    return;
  }
  if (!slot.requires_grad() && !g.requires_grad() && slot.sole_handle() && slot.value().sole_owner() &&
      slot.value().dtype() == g.value().dtype()) {
    Tensor sum = slot.value();  // a second handle on the buffer, for the in-place kernel
    add_(sum, g.value());
    return;
  }
  slot = add(slot, g);
}

void check_grad_shape(const Node& node, std::size_t i, const Var& g, const Var& input) {
  if (!(g.shape() == input.shape()))
    fail("[backward] internal: '{}' returned a gradient of shape {} for its input {} of shape {}", node.name(),
         g.shape().str(), i, input.shape().str());
}

// Gradients of a first-order-only node, made differentiable in appearance only: if a
// higher-order gradient later flows into them, it fails naming the op.
std::vector<Var> first_order_grads(Node& node, const GradContext& ctx, bool create_graph) {
  std::vector<Var> gs;
  {
    NoGradGuard no_grad;
    gs = node.backward(ctx);
  }
  if (!create_graph) return gs;
  std::vector<Var> deps = node.inputs();
  deps.push_back(ctx.grad);
  for (Var& g : gs) {
    if (!g.defined()) continue;
    const char* name = node.name();
    g = record("first_order_only", g.value(), deps, [name](const GradContext&) -> std::vector<Var> {
      fail("[{}] has only a first-order backward: a second-order gradient (create_graph) cannot pass through it", name);
    });
  }
  return gs;
}

// The shared core of backward() and grad(). With `targets` empty, gradients of every
// leaf that requires grad are accumulated into its .grad; otherwise the gradients of the
// targets are returned.
}  // namespace

// Per leaf, the factors (left_k, right_k) of its deferred gradient Σ_k left_kᵀ·right_k, in the
// order the nodes left them; multiplied into the leaves' .grad at the end of the pass.
class DeferredOuterGrads {
 public:
  void add(const Var& leaf, Tensor left, Tensor right) {
    const Shape& w = leaf.shape();
    if (left.rank() != 2 || right.rank() != 2 || w.rank() != 2 || left.size(0) != right.size(0) ||
        left.size(1) != w[0] || right.size(1) != w[1])
      fail("[backward] internal: deferred factors {} and {} do not make a gradient of shape {}", left.shape().str(),
           right.shape().str(), w.str());
    for (Entry& e : entries_)
      if (e.leaf.same(leaf)) {
        e.lefts.push_back(std::move(left));
        e.rights.push_back(std::move(right));
        return;
      }
    entries_.push_back({leaf, {std::move(left)}, {std::move(right)}});
  }

  // One product per leaf over the rows of all its factors.
  void materialize() {
    for (Entry& e : entries_) {
      const Tensor left = e.lefts.size() == 1 ? e.lefts[0] : concat(e.lefts, 0);
      const Tensor right = e.rights.size() == 1 ? e.rights[0] : concat(e.rights, 0);
      accumulate(e.leaf.impl()->grad, Var(matmul(left, right, true, false)));
    }
    entries_.clear();
  }

 private:
  struct Entry {
    Var leaf;  // kept alive: the node that named it may be released before the end of the pass
    std::vector<Tensor> lefts, rights;
  };
  std::vector<Entry> entries_;  // a model's few weights: a linear search is enough
};

void GradContext::defer_outer(std::size_t i, Tensor left, Tensor right) const {
  if (!can_defer(i)) fail("[backward] internal: input {}'s gradient cannot be deferred here", i);
  deferred->add(inputs[i], std::move(left), std::move(right));
}

namespace {

std::vector<Var> run(const std::vector<Var>& roots, const std::vector<Var>& root_grads, const std::vector<Var>& targets,
                     bool retain_graph, bool create_graph) {
  const std::uint64_t epoch = next_epoch();
  const bool to_leaves = targets.empty();
  for (std::size_t i = 0; i < targets.size(); ++i) targets[i].impl()->target = static_cast<std::int64_t>(i);
  WorkspaceLease lease;
  Workspace& ws = *lease;
  std::vector<std::shared_ptr<VarImpl>>& order = ws.order;
  topological_order(roots, epoch, order, ws.stack);
  auto is_target = [&](VarImpl* v) {
    return !to_leaves && v->target >= 0 && v->target < static_cast<std::int64_t>(targets.size()) &&
           targets[v->target].impl() == v;
  };

  // needed[i]: some target (or some leaf that requires grad) is reachable from order[i].
  std::vector<char>& needed = ws.needed;
  needed.assign(order.size(), 0);
  for (std::size_t i = 0; i < order.size(); ++i) {
    VarImpl* v = order[i].get();
    bool need = is_target(v);
    for (const Var& in : v->grad_fn->inputs()) {
      VarImpl* p = in.impl();
      if (!p) continue;
      if (p->grad_fn && p->visit_epoch == epoch) need = need || needed[p->order];
      else if (!p->grad_fn) need = need || (to_leaves ? p->requires_grad : is_target(p));
    }
    needed[i] = need;
  }

  std::vector<Var>& slots = ws.slots;
  slots.resize(order.size());
  std::vector<Var> results(targets.size());
  auto deliver = [&](VarImpl* v, Var g) {
    if (v->grad_fn && v->visit_epoch == epoch) accumulate(slots[v->order], std::move(g));
    else if (is_target(v)) accumulate(results[v->target], std::move(g));
    else if (to_leaves && v->requires_grad) accumulate(v->grad, create_graph ? std::move(g) : g.detach());
  };
  for (std::size_t i = 0; i < roots.size(); ++i) deliver(roots[i].impl(), root_grads[i]);

  // Factored weight gradients (GradContext::defer_outer), where they land in .grad as values.
  const bool defer = to_leaves && !create_graph;
  DeferredOuterGrads deferred;
  std::vector<char>& needs = ws.needs;
  for (std::size_t i = order.size(); i-- > 0;) {
    std::shared_ptr<VarImpl> owned = std::move(order[i]);  // freed after its turn
    VarImpl* v = owned.get();
    Var g = std::move(slots[i]);
    if (!g.defined()) continue;
    if (is_target(v)) accumulate(results[v->target], g);
    if (!needed[i]) continue;
    Node& node = *v->grad_fn;
    const std::vector<Var>& inputs = node.inputs();
    needs.assign(inputs.size(), 0);
    bool any = false;
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      VarImpl* p = inputs[k].impl();
      if (!p || !p->requires_grad) continue;
      bool want = (p->grad_fn && p->visit_epoch == epoch) ? needed[p->order] != 0
                                                          : (to_leaves ? p->requires_grad : is_target(p));
      needs[k] = want;
      any = any || want;
    }
    if (any) {
      // The node's own output, for backward formulas written with it (sigmoid, exp, ...).
      Var output = share(v);
      std::vector<Var> gs;
      GradContext ctx{g, output, inputs, needs, defer ? &deferred : nullptr};
      gs = node.higher_order() ? node.backward(ctx) : first_order_grads(node, ctx, create_graph);
      if (gs.size() != inputs.size())
        fail("[backward] internal: '{}' returned {} gradients for {} inputs", node.name(), gs.size(), inputs.size());
      for (std::size_t k = 0; k < inputs.size(); ++k) {
        if (!needs[k] || !gs[k].defined()) continue;
        check_grad_shape(node, k, gs[k], inputs[k]);
        deliver(inputs[k].impl(), std::move(gs[k]));
      }
    }
    if (!retain_graph) node.release();
  }
  deferred.materialize();
  for (const Var& t : targets) t.impl()->target = -1;
  return results;
}

Var ones_like_scalar(const Var& root, const char* op) {
  if (root.numel() != 1)
    fail("[{}] output of shape {} is not a scalar: pass grad_output (a tensor of the same shape)", op, root.shape().str());
  return Var(Tensor::ones(root.shape(), root.dtype()));
}

void check_grad_output(const Var& out, const Var& g, const char* op) {
  if (!(g.shape() == out.shape()))
    fail("[{}] grad_output of shape {} does not match the output's shape {}", op, g.shape().str(), out.shape().str());
  if (g.dtype() != out.dtype()) fail("[{}] grad_output is {}, the output is {}", op, dtype_name(g.dtype()), dtype_name(out.dtype()));
}

}  // namespace

void backward(const Var& root, const Var& grad_output, BackwardOptions options) {
  if (!root.defined()) fail("[backward] called on an undefined Var");
  if (!root.requires_grad()) fail("[backward] the output does not require grad: no parameter it depends on requires grad");
  Var g = grad_output.defined() ? grad_output : ones_like_scalar(root, "backward");
  check_grad_output(root, g, "backward");
  GradModeGuard mode(options.create_graph);
  run({root}, {g}, {}, options.retain_graph || options.create_graph, options.create_graph);
}

std::vector<Var> grad(const std::vector<Var>& outputs, const std::vector<Var>& inputs, const std::vector<Var>& grad_outputs,
                      GradOptions options) {
  if (!grad_outputs.empty() && grad_outputs.size() != outputs.size())
    fail("[grad] {} grad_outputs for {} outputs", grad_outputs.size(), outputs.size());
  std::vector<Var> roots, root_grads;
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const Var& out = outputs[i];
    if (!out.defined()) fail("[grad] output {} is undefined", i);
    Var g = (grad_outputs.empty() || !grad_outputs[i].defined()) ? ones_like_scalar(out, "grad") : grad_outputs[i];
    check_grad_output(out, g, "grad");
    if (!out.requires_grad()) continue;  // a constant output contributes nothing
    roots.push_back(out);
    root_grads.push_back(g);
  }
  for (std::size_t j = 0; j < inputs.size(); ++j) {
    if (!inputs[j].defined()) fail("[grad] input {} is undefined", j);
    for (std::size_t k = 0; k < j; ++k)
      if (inputs[k].same(inputs[j])) fail("[grad] input {} is the same Var as input {}", j, k);
  }
  GradModeGuard mode(options.create_graph);
  std::vector<Var> result =
      roots.empty() ? std::vector<Var>(inputs.size())
                    : run(roots, root_grads, inputs, options.retain_graph.value_or(options.create_graph), options.create_graph);
  for (std::size_t j = 0; j < inputs.size(); ++j)
    if (!result[j].defined() && !options.allow_unused)
      fail("[grad] input {} (shape {}) is not used to compute the outputs; pass allow_unused to get an undefined gradient", j,
           inputs[j].shape().str());
  return result;
}

}  // namespace mograd
