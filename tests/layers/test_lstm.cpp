// LSTMCell and LSTM: the equations by hand, thread-count determinism, and what the stack
// does besides the cell (residual, dropout), tested here with the LSTM. What every cell
// does alike (fused against composite, reversal, states, errors) is in
// test_recurrent_cells.cpp; the finite-difference checks are the registered cases
// (layers/recurrent_op_cases.cpp, run by test_layer_gradchecks.cpp).
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/lstm.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "tests/layers/recurrent_test_support.h"

namespace mograd {
namespace {

using namespace recurrent_test;

// ---------------------------------------------------------------------------------------
// LSTMCell

TEST(LstmCell, OneStepMatchesTheEquationsWrittenOut) {
  const std::int64_t B = 2, In = 3, H = 2;
  Generator g(3);
  LSTMCell cell(In, H, g, {.dtype = f64});
  Tensor x = randn(g, {B, In}), h = randn(g, {B, H}), c = randn(g, {B, H});
  const double *wi = cell.w_ih().value().data<double>(), *wh = cell.w_hh().value().data<double>();
  const double *bi = cell.b_ih().value().data<double>(), *bh = cell.b_hh().value().data<double>();
  std::vector<double> want_h(B * H), want_c(B * H);
  for (std::int64_t b = 0; b < B; ++b) {
    std::vector<double> a(4 * H);
    for (std::int64_t k = 0; k < 4 * H; ++k) {
      a[k] = bi[k] + bh[k];
      for (std::int64_t i = 0; i < In; ++i) a[k] += x.at({b, i}) * wi[i * 4 * H + k];
      for (std::int64_t m = 0; m < H; ++m) a[k] += h.at({b, m}) * wh[m * 4 * H + k];
    }
    for (std::int64_t j = 0; j < H; ++j) {
      double ig = sigmoid_d(a[j]), fg = sigmoid_d(a[H + j]), gg = std::tanh(a[2 * H + j]), og = sigmoid_d(a[3 * H + j]);
      want_c[b * H + j] = fg * c.at({b, j}) + ig * gg;
      want_h[b * H + j] = og * std::tanh(want_c[b * H + j]);
    }
  }
  for (RecurrentImpl impl : {RecurrentImpl::composite, RecurrentImpl::fused}) {
    cell.set_impl(impl);
    LSTMState s = cell(Var(x), {Var(h), Var(c)});
    std::vector<double> got_h = s.h.value().to_vector(), got_c = s.c.value().to_vector();
    for (std::int64_t k = 0; k < B * H; ++k) {
      EXPECT_NEAR(got_h[k], want_h[k], 1e-14) << "h " << k << (impl == RecurrentImpl::fused ? " fused" : " composite");
      EXPECT_NEAR(got_c[k], want_c[k], 1e-14) << "c " << k << (impl == RecurrentImpl::fused ? " fused" : " composite");
    }
  }
}

// ---------------------------------------------------------------------------------------
// LSTM over sequences

TEST(Lstm, SameBitsAtOneAndTwoThreads) {
  // H = 72 splits its units 32 + 40 between two threads: a range that is not a whole
  // number of SIMD packets.
  for (auto [bidirectional, hidden] : {std::pair{false, 64}, std::pair{true, 64}, std::pair{false, 72}}) {
    Generator g(6);
    LSTM lstm(32, hidden, g, {.num_layers = 2, .bidirectional = bidirectional});
    Var x = leaf(randn(g, {16, 12, 32}, 1.0, Dtype::f32));
    std::vector<std::string> names;
    std::vector<Var> leaves = leaves_of(lstm, names, {x}, {"x"});
    const int before = num_threads();
    set_num_threads(1);
    Outcome one = evaluate([&] { return lstm(x); }, leaves);
    set_num_threads(2);
    Outcome two = evaluate([&] { return lstm(x); }, leaves);
    set_num_threads(before);
    SCOPED_TRACE(std::string(bidirectional ? "bidirectional" : "unidirectional") + " H " + std::to_string(hidden));
    expect_bitwise(one, two);
  }
}

TEST(Lstm, ResidualAddsTheInputWhereSizesMatch) {
  const std::int64_t B = 2, T = 5, In = 3, H = 4;
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    Generator g1(4), g2(4);
    LSTM res(In, H, g1, {.num_layers = 2, .residual = true, .impl = impl, .dtype = f64});
    LSTM plain(In, H, g2, {.num_layers = 2, .impl = impl, .dtype = f64});  // the same weights
    Generator gx(1);
    Var x(randn(gx, {B, T, In}));
    // Layer 0 (3 -> 4): no residual; layer 1 (4 -> 4): y = LSTM_1(y0) + y0.
    std::vector<RecurrentWeights> w = plain.weights();
    LSTMOptions one{.impl = impl};
    Var y0 = recurrent_stack<LSTMCell>(x, std::span(w).subspan(0, 1), {}, one, false).output;
    Var y1 = recurrent_stack<LSTMCell>(y0, std::span(w).subspan(1, 1), {}, one, false).output;
    EXPECT_LE(max_abs_diff(res(x).value(), (y1 + y0).value()), 1e-14);
    EXPECT_GT(max_abs_diff(res(x).value(), plain(x).value()), 1e-3);
  }
}

TEST(Lstm, DropoutOnlyInTrainingWithTheSameMaskForTheSameSeed) {
  const std::int64_t B = 3, T = 5, In = 3, H = 4;
  const double p = 0.3;
  Generator gx(1);
  Var x(randn(gx, {B, T, In}));
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    Generator g(4), drop(17), drop_again(17), other(18);
    LSTM lstm(In, H, g, {.num_layers = 2, .dropout = p, .impl = impl, .dtype = f64, .dropout_generator = &drop});
    std::vector<RecurrentWeights> w = lstm.weights();
    LSTMOptions one{.impl = impl};
    // What training mode must compute: layer 1 reads layer 0's output times a mask of
    // 0 and 1/(1 − p), the mask drawn from the generator.
    Var y0 = recurrent_stack<LSTMCell>(x, std::span(w).subspan(0, 1), {}, one, false).output;
    Tensor mask = mul_scalar(rand_bernoulli(y0.shape(), 1.0 - p, drop_again, f64), 1.0 / (1.0 - p));
    Var want = recurrent_stack<LSTMCell>(y0 * Var(mask), std::span(w).subspan(1, 1), {}, one, false).output;
    Tensor trained = lstm(x).value();
    EXPECT_LE(max_abs_diff(trained, want.value()), 1e-14);
    // The same seed gives the same masks; another seed, others.
    drop = Generator(17);
    EXPECT_EQ(lstm(x).value().to_vector(), trained.to_vector());
    drop = other;
    EXPECT_GT(max_abs_diff(lstm(x).value(), trained), 1e-6);
    // Evaluation: no dropout, the generator untouched.
    lstm.eval();
    Generator before = drop;
    Var no_drop = recurrent_stack<LSTMCell>(y0, std::span(w).subspan(1, 1), {}, one, false).output;
    EXPECT_LE(max_abs_diff(lstm(x).value(), no_drop.value()), 1e-14);
    EXPECT_EQ(drop.next_u64(), before.next_u64());
  }
}

}  // namespace
}  // namespace mograd
