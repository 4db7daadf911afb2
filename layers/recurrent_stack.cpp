#include "layers/recurrent_stack.h"

#include "layers/activations.h"

namespace mograd {

std::vector<std::int64_t> reversed_time(std::int64_t T) {
  std::vector<std::int64_t> idx(static_cast<std::size_t>(T));
  for (std::int64_t t = 0; t < T; ++t) idx[t] = T - 1 - t;
  return idx;
}

void check_stack_sizes(const RecurrentOptions& options, std::size_t weights, std::size_t initial) {
  const std::size_t D = options.bidirectional ? 2 : 1;
  if (options.num_layers < 1 || weights != static_cast<std::size_t>(options.num_layers) * D)
    fail("[recurrent_stack] expected {} layers × {} directions of weights, got {}", options.num_layers, D, weights);
  if (initial != 0 && initial != weights)
    fail("[recurrent_stack] expected {} initial states (layers × directions), got {}", weights, initial);
}

Var between_layers(const Var& y_in, const Var& input, const RecurrentOptions& options, bool training, bool last,
                   Generator& gen) {
  Var y = y_in;
  if (options.residual && input.size(2) == y.size(2)) y = y + input;
  return last ? y : dropout(y, options.dropout, training, gen);
}

void check_stack_options(const std::string& name, std::int64_t in, std::int64_t hidden, const RecurrentOptions& options) {
  if (in < 1 || hidden < 1) fail("[{}] sizes must be positive, got {} -> {}", name, in, hidden);
  if (options.num_layers < 1) fail("[{}] needs at least one layer, got {}", name, options.num_layers);
  if (!(options.dropout >= 0.0 && options.dropout < 1.0))
    fail("[{}] dropout must be in [0, 1), got {}", name, options.dropout);
}

void check_sequence_input(const std::string& name, const Var& x, std::int64_t in, Dtype dtype) {
  if (x.rank() != 3 || x.size(2) != in) fail("[{}] expected input [B, T, {}], got {}", name, in, x.shape().str());
  if (x.size(1) < 1) fail("[{}] expected at least one time step, got input {}", name, x.shape().str());
  if (x.dtype() != dtype) fail("[{}] input is {}, the weights are {}", name, dtype_name(x.dtype()), dtype_name(dtype));
}

std::string describe_stack(const std::string& name, std::int64_t in, std::int64_t out, const RecurrentOptions& options) {
  std::string extras;
  if (options.num_layers > 1) extras += fmt::format(", {} layers", options.num_layers);
  if (options.dropout > 0.0) extras += fmt::format(", dropout {}", options.dropout);
  if (options.residual) extras += ", residual";
  if (options.impl == RecurrentImpl::composite) extras += ", composite";
  return fmt::format("{}({} -> {}{})", name, in, out, extras);
}

}  // namespace mograd
