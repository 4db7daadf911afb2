// Matrix products. For C = op(A)·op(B) the gradients are again products of G, A and B
// with transpose flags, so no transposed copy is ever made and mm is closed under
// differentiation:
//   dA = ta ? op(B)·Gᵀ : G·op(B)ᵀ        dB = tb ? Gᵀ·op(A) : op(A)ᵀ·G
#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/ops_linalg.h"

namespace mograd {

Var mm(const Var& a, const Var& b, bool ta, bool tb) {
  Tensor value;
  if (a.rank() == 2 && b.rank() == 2) value = matmul(a.value(), b.value(), ta, tb);
  else if (a.rank() == 3 && b.rank() == 3) value = bmm(a.value(), b.value(), ta, tb);
  else fail("[matmul] expected two matrices or two batches of matrices, got {} and {}", a.shape().str(), b.shape().str());
  return record("matmul", std::move(value), {a, b}, [ta, tb](const GradContext& c) {
    const Var &a = c.inputs[0], &b = c.inputs[1], &g = c.grad;
    Var ga, gb;
    if (c.needs_grad(0)) ga = ta ? mm(b, g, tb, true) : mm(g, b, false, !tb);
    if (c.needs_grad(1)) gb = tb ? mm(g, a, true, ta) : mm(a, g, !ta, false);
    return grads(ga, gb);
  });
}

Var matmul(const Var& a, const Var& b) {
  if (a.rank() > 2 && b.rank() == 2) {
    // Fold the leading dimensions of a into its rows: one GEMM, no copy.
    std::vector<std::int64_t> out = a.shape().vec();
    out.back() = b.shape()[1];
    return reshape(mm(reshape(a, {-1, a.shape()[a.rank() - 1]}), b, false, false), out);
  }
  return mm(a, b, false, false);
}

}  // namespace mograd
