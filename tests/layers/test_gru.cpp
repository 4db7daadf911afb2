// GRUCell and GRU: the equations by hand, the sequence as the cell looped, float32's
// packets, deferred gradients over a sequence. What every cell does alike is in
// test_recurrent_cells.cpp; what the stack does besides the cell (residual, dropout) is
// tested with the LSTM (test_lstm.cpp). The finite-difference checks are the registered
// cases (layers/recurrent_op_cases.cpp), the PyTorch parity tests/train/test_pytorch_parity.cpp.
#include <gtest/gtest.h>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/gru.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "tests/layers/recurrent_test_support.h"

namespace mograd {
namespace {

using namespace recurrent_test;

// ---------------------------------------------------------------------------------------
// GRUCell

TEST(GruCell, OneStepMatchesTheEquationsWrittenOut) {
  const std::int64_t B = 2, In = 3, H = 2;
  Generator g(3);
  GRUCell cell(In, H, g, {.dtype = f64});
  Tensor x = randn(g, {B, In}), h = randn(g, {B, H});
  const double *wi = cell.w_ih().value().data<double>(), *wh = cell.w_hh().value().data<double>();
  const double *bi = cell.b_ih().value().data<double>(), *bh = cell.b_hh().value().data<double>();
  std::vector<double> want(B * H), want_from_zeros(B * H);
  for (std::int64_t b = 0; b < B; ++b) {
    std::vector<double> gi(3 * H), gh(3 * H);
    for (std::int64_t k = 0; k < 3 * H; ++k) {
      gi[k] = bi[k];
      gh[k] = bh[k];
      for (std::int64_t i = 0; i < In; ++i) gi[k] += x.at({b, i}) * wi[i * 3 * H + k];
      for (std::int64_t m = 0; m < H; ++m) gh[k] += h.at({b, m}) * wh[m * 3 * H + k];
    }
    for (std::int64_t j = 0; j < H; ++j) {
      double r = sigmoid_d(gi[j] + gh[j]), z = sigmoid_d(gi[H + j] + gh[H + j]);
      double n = std::tanh(gi[2 * H + j] + r * gh[2 * H + j]);
      want[b * H + j] = (1 - z) * n + z * h.at({b, j});
      // From h = 0: gh is b_hh alone.
      r = sigmoid_d(gi[j] + bh[j]), z = sigmoid_d(gi[H + j] + bh[H + j]);
      n = std::tanh(gi[2 * H + j] + r * bh[2 * H + j]);
      want_from_zeros[b * H + j] = (1 - z) * n;
    }
  }
  for (RecurrentImpl impl : {RecurrentImpl::composite, RecurrentImpl::fused}) {
    SCOPED_TRACE(impl == RecurrentImpl::fused ? "fused" : "composite");
    cell.set_impl(impl);
    std::vector<double> got = cell(Var(x), {Var(h)}).h.value().to_vector();
    std::vector<double> got_zeros = cell(Var(x)).h.value().to_vector();
    for (std::int64_t k = 0; k < B * H; ++k) {
      EXPECT_NEAR(got[k], want[k], 1e-14) << k;
      EXPECT_NEAR(got_zeros[k], want_from_zeros[k], 1e-14) << k;
    }
  }
}

// backward() over a whole bidirectional sequence: one gru_fused node per direction, W_hh's
// gradient one deferred product over all steps' rows.
TEST(Gru, DeferredWeightGradientsOfASequenceEqualTheOnesGradReturns) {
  Generator g(8);
  BiGRU gru(3, 4, g, {.num_layers = 2, .dtype = f64});
  Var x(randn(g, {2, 5, 3}));
  const std::vector<Var> params = gru.parameters();
  const std::vector<Var> expected = grad({sum(square(gru(x)))}, params);
  backward(sum(square(gru(x))));
  for (std::size_t i = 0; i < params.size(); ++i) {
    ASSERT_TRUE(params[i].grad().defined()) << i;
    EXPECT_LE(max_abs_diff(params[i].grad().value(), expected[i].value()), 1e-12) << i;
  }
}

// ---------------------------------------------------------------------------------------
// GRU over sequences

// float32 runs the gate math on SIMD packets with Eigen's approximations of σ and tanh (a
// few ulp), over a hidden size that ends in a partial packet.
TEST(Gru, Float32FusedMatchesCompositeToAFewUlp) {
  Generator g(3);
  BiGRU gru(16, 21, g, {.num_layers = 2});
  Var x = leaf(randn(g, {4, 9, 16}, 1.0, Dtype::f32));
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(gru, names, {x}, {"x"});
  gru.set_impl(RecurrentImpl::fused);
  Outcome fused = evaluate([&] { return gru(x); }, leaves);
  gru.set_impl(RecurrentImpl::composite);
  expect_same(fused, evaluate([&] { return gru(x); }, leaves), 2e-5, names);
}

TEST(Gru, SequenceIsTheCellLoopedOverTime) {
  const std::int64_t B = 2, T = 6, In = 3, H = 4;
  Generator g(7);
  GRU gru(In, H, g, {.dtype = f64});
  Tensor x = randn(g, {B, T, In});
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    gru.set_impl(impl);
    GRUState s;
    std::vector<Tensor> hs;
    for (std::int64_t t = 0; t < T; ++t) {
      s = gru.cell(0)(Var(slice(x, 1, t, t + 1).reshape({B, In})), s);
      hs.push_back(s.h.value().reshape({B, 1, H}));
    }
    EXPECT_LE(max_abs_diff(gru(Var(x)).value(), concat(hs, 1)), 1e-14);
  }
}

}  // namespace
}  // namespace mograd
