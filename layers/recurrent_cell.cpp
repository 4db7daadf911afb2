#include "layers/recurrent_cell.h"

#include <cmath>
#include <fmt/format.h>

#include "layers/init.h"

namespace mograd {

RecurrentCell::RecurrentCell(const char* name, std::int64_t gates, std::int64_t in, std::int64_t hidden, Generator& gen,
                             RecurrentCellOptions options)
    : name_(name), in_(in), hidden_(hidden), impl_(options.impl) {
  if (in < 1 || hidden < 1) fail("[{}] sizes must be positive, got {} -> {}", name, in, hidden);
  const double bound = 1.0 / std::sqrt(static_cast<double>(hidden));
  w_ih_ = &register_parameter("w_ih", uniform_init({in, gates * hidden}, bound, gen, options.dtype));
  w_hh_ = &register_parameter("w_hh", uniform_init({hidden, gates * hidden}, bound, gen, options.dtype));
  b_ih_ = &register_parameter("b_ih", uniform_init({gates * hidden}, bound, gen, options.dtype));
  b_hh_ = &register_parameter("b_hh", uniform_init({gates * hidden}, bound, gen, options.dtype));
}

void RecurrentCell::check_input(const Var& x) const {
  if (x.rank() != 2 || x.size(1) != in_) fail("[{}] expected input [B, {}], got {}", name_, in_, x.shape().str());
  if (x.dtype() != w_ih_->dtype())
    fail("[{}] input is {}, the weights are {}", name_, dtype_name(x.dtype()), dtype_name(w_ih_->dtype()));
}

void RecurrentCell::check_state_part(const char* who, const Var& v, const char* part, std::int64_t batch,
                                     std::int64_t hidden, Dtype dtype, const std::string& which) {
  if (!v.defined()) return;
  if (!(v.shape() == Shape{batch, hidden}))
    fail("[{}] expected {}state {} [{}, {}] (batch, hidden), got {}", who, which, part, batch, hidden, v.shape().str());
  if (v.dtype() != dtype)
    fail("[{}] {}state {} is {}, the input is {}", who, which, part, dtype_name(v.dtype()), dtype_name(dtype));
}

const char* recurrent_cell_name(RecurrentCellKind kind) { return kind == RecurrentCellKind::gru ? "gru" : "lstm"; }

RecurrentCellKind parse_recurrent_cell(const std::string& name) {
  if (name == "lstm") return RecurrentCellKind::lstm;
  if (name == "gru") return RecurrentCellKind::gru;
  fail("unknown recurrent cell '{}', expected lstm or gru", name);
}

std::string RecurrentCell::describe() const {
  return fmt::format("{}({} -> {}{})", name_, in_, hidden_, impl_ == RecurrentImpl::composite ? ", composite" : "");
}

}  // namespace mograd
