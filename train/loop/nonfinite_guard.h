#pragma once
// The check every training runs between its backward pass and its optimizer step
// (TrainingRun::step_ok): are the loss terms and every trainable parameter's gradient
// finite? A NaN or Inf that reached the weights would spread through Adam's moments into
// every later step and into the checkpoints, so the step must not happen.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "optim/optimizer.h"

namespace mograd {

// The loss terms of one step, by name, as the epoch log names them.
using LossTerms = std::vector<std::pair<std::string, double>>;

// "" when every term and gradient is finite; else what is not, for an error or a log line:
// "the loss terms are mse nan, der 0.0021, dis 0.013; the gradient of '0.w_ih' holds nan at
// element 17 of 8192 (3 of 6 parameters' gradients are not finite)".
std::string nonfinite_in_step(const LossTerms& terms, const NamedParameters& params);

// Test-only: MOGRAD_POISON_GRAD=E:B writes a NaN into the first gradient of `params` at
// epoch E, batch B (1-based), and E:B:STEP only at the step of that name (e.g. "G step"),
// so tests see the guard stop (or skip) a real training (tests/cli/numerical_guard.sh).
// Unset, nothing happens.
void poison_gradient_for_test(std::int64_t epoch, std::int64_t batch, const std::string& step,
                              const NamedParameters& params);

}  // namespace mograd
