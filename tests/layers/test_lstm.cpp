// LSTMCell, LSTM and BiLSTM: the equations by hand, fused against composite (values and
// every gradient, float64), first-order-only errors, reversal, residual, dropout, states,
// thread-count determinism and error messages. The finite-difference checks are the
// registered cases (layers/recurrent_op_cases.cpp, run by test_layer_gradchecks.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/lstm.h"
#include "layers/lstm_kernels.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "tests/layers/recurrent_test_support.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using namespace recurrent_test;
using test::error_of;
using test::random_tensor;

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

TEST(LstmCell, ParametersAreNamedShapedAndBoundedLikePytorch) {
  Generator g(1);
  LSTMCell cell(3, 16, g);
  std::vector<std::pair<std::string, Shape>> want = {{"w_ih", {3, 64}}, {"w_hh", {16, 64}}, {"b_ih", {64}}, {"b_hh", {64}}};
  auto params = cell.named_parameters();
  ASSERT_EQ(params.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(params[i].first, want[i].first);
    EXPECT_EQ(params[i].second.shape(), want[i].second);
    for (double v : params[i].second.value().to_vector()) EXPECT_LE(std::abs(v), 0.25);  // 1/√16
  }
  EXPECT_EQ(cell.describe(), "LSTMCell(3 -> 16)");
}

TEST(LstmCell, FusedMatchesCompositeValuesAndGradients) {
  Generator g(5);
  LSTMCell cell(3, 4, g, {.dtype = f64});
  Var x = leaf(randn(g, {2, 3})), h = leaf(randn(g, {2, 4}, 0.5)), c = leaf(randn(g, {2, 4}, 0.5));
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(cell, names, {x, h, c}, {"x", "h", "c"});
  auto run = [&](RecurrentImpl impl, bool with_state) {
    cell.set_impl(impl);
    return evaluate([&] {
      LSTMState s = with_state ? cell(x, {h, c}) : cell(x);
      return concat({s.h, s.c}, 1);
    }, leaves);
  };
  for (bool with_state : {true, false}) {
    SCOPED_TRACE(with_state ? "with state" : "zero state");
    expect_same(run(RecurrentImpl::fused, with_state), run(RecurrentImpl::composite, with_state), 1e-12, names);
  }
}

TEST(LstmCell, FeedbackLoopFusedMatchesComposite) {
  // The cleaner's loop: the output of a step is the next step's input.
  Generator g(8);
  LSTMCell cell(4, 4, g, {.dtype = f64});
  Var x0 = leaf(randn(g, {3, 4}));
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(cell, names, {x0}, {"x0"});
  auto run = [&](RecurrentImpl impl) {
    cell.set_impl(impl);
    return evaluate([&] {
      Var x = x0;
      LSTMState s;
      std::vector<Var> outs;
      for (int step = 0; step < 6; ++step) {
        s = cell(x, s);
        x = s.h;
        outs.push_back(s.h);
      }
      return concat(outs, 1);
    }, leaves);
  };
  expect_same(run(RecurrentImpl::fused), run(RecurrentImpl::composite), 1e-12, names);
}

// backward() takes the fused cell's weight gradients as factors and multiplies them after
// the pass (GradContext::defer_outer); they must equal the per-step ones grad() returns,
// and add to what .grad already holds.
TEST(LstmCell, DeferredWeightGradientsOfALoopEqualThePerStepOnes) {
  Generator g(8);
  LSTMCell cell(4, 4, g, {.dtype = f64});
  Var x0 = leaf(randn(g, {3, 4}));
  auto loss = [&] {
    Var x = x0, total;
    LSTMState s;
    for (int step = 0; step < 6; ++step) {
      s = cell(x, s);
      x = s.h;
      total = total.defined() ? total + sum(s.h * s.h) : sum(s.h * s.h);
    }
    return total;
  };
  const std::vector<Var> params = cell.parameters();
  const std::vector<Var> expected = grad({loss()}, params);
  backward(loss());
  backward(loss());
  for (std::size_t i = 0; i < params.size(); ++i) {
    ASSERT_TRUE(params[i].grad().defined()) << i;
    EXPECT_LE(max_abs_diff(params[i].grad().value(), mul_scalar(expected[i].value(), 2.0)), 1e-12) << i;
  }
}

TEST(LstmCell, SecondOrderThroughTheFusedCellNamesTheOp) {
  Generator g(2);
  LSTMCell cell(3, 4, g, {.dtype = f64});
  Var x = leaf(randn(g, {2, 3}));
  LSTMState s = cell(x);
  Var gx = grad({sum(square(s.h))}, {x}, {}, {.create_graph = true})[0];
  std::string msg = error_of([&] { grad({sum(square(gx))}, {x}); });
  EXPECT_NE(msg.find("lstm_cell_fused"), std::string::npos) << msg;
  EXPECT_NE(msg.find("first-order"), std::string::npos) << msg;
  // The composite cell is the route for gradients of gradients.
  cell.set_impl(RecurrentImpl::composite);
  s = cell(x);
  gx = grad({sum(square(s.h))}, {x}, {}, {.create_graph = true})[0];
  EXPECT_NO_THROW(grad({sum(square(gx))}, {x}));
}

TEST(LstmCell, ShapeErrorsNameTheLayerAndTheShapes) {
  Generator g(1);
  LSTMCell cell(3, 4, g);
  std::string msg = error_of([&] { cell(Var(Tensor::zeros({2, 5}))); });
  EXPECT_NE(msg.find("[LSTMCell]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[B, 3]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5]"), std::string::npos) << msg;
  msg = error_of([&] { cell(Var(Tensor::zeros({2, 3})), {Var(Tensor::zeros({2, 5})), Var()}); });
  EXPECT_NE(msg.find("[LSTMCell]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 4]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5]"), std::string::npos) << msg;
}

// ---------------------------------------------------------------------------------------
// LSTM over sequences

// A stack run in both implementations, with initial states, final states and dropout
// (each run draws its masks from a generator with the same seed).
Outcome run_stack(LSTM& lstm, RecurrentImpl impl, const Var& x, const std::vector<LSTMState>& initial,
                  const std::vector<Var>& leaves) {
  lstm.set_impl(impl);
  return evaluate([&] {
    LSTMResult r = lstm.forward(x, initial);
    std::vector<Var> parts{reshape(r.output, {x.size(0), -1})};
    for (const LSTMState& s : r.final) parts.insert(parts.end(), {s.h, s.c});
    return concat(parts, 1);
  }, leaves);
}

struct StackCase {
  const char* name;
  std::int64_t B, T, in, H, layers;
  bool bidirectional, residual;
  double dropout;
};

class LstmStack : public ::testing::TestWithParam<StackCase> {};

TEST_P(LstmStack, FusedMatchesCompositeValuesAndAllGradients) {
  const StackCase& p = GetParam();
  Generator g(21);
  Generator dropout_a(4), dropout_b(4);
  LSTMOptions o{.num_layers = p.layers, .bidirectional = p.bidirectional, .dropout = p.dropout, .residual = p.residual,
                .dtype = f64, .dropout_generator = &dropout_a};
  LSTM lstm(p.in, p.H, g, o);
  const std::int64_t D = p.bidirectional ? 2 : 1;
  Var x = leaf(randn(g, {p.B, p.T, p.in}));
  std::vector<LSTMState> initial;
  std::vector<Var> extra{x};
  std::vector<std::string> extra_names{"x"};
  for (std::int64_t k = 0; k < p.layers * D; ++k) {
    initial.push_back({leaf(randn(g, {p.B, p.H}, 0.5)), leaf(randn(g, {p.B, p.H}, 0.5))});
    extra.insert(extra.end(), {initial.back().h, initial.back().c});
    extra_names.insert(extra_names.end(), {"h0_" + std::to_string(k), "c0_" + std::to_string(k)});
  }
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(lstm, names, extra, extra_names);
  Outcome fused = run_stack(lstm, RecurrentImpl::fused, x, initial, leaves);
  // The same masks for the composite run: a generator in the same state.
  dropout_a = dropout_b;
  Outcome composite = run_stack(lstm, RecurrentImpl::composite, x, initial, leaves);
  expect_same(fused, composite, 1e-10, names);
  // Also without initial states and without final states (the plain forward).
  dropout_a = dropout_b;
  lstm.set_impl(RecurrentImpl::fused);
  Outcome plain_fused = evaluate([&] { return lstm(x); }, leaves);
  dropout_a = dropout_b;
  lstm.set_impl(RecurrentImpl::composite);
  Outcome plain_composite = evaluate([&] { return lstm(x); }, leaves);
  expect_same(plain_fused, plain_composite, 1e-10, names);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, LstmStack,
    ::testing::Values(StackCase{"one_layer", 2, 5, 3, 4, 1, false, false, 0.0},
                      StackCase{"two_layers_residual_dropout", 3, 7, 3, 5, 2, false, true, 0.3},
                      StackCase{"residual_everywhere", 2, 6, 5, 5, 3, false, true, 0.0},
                      StackCase{"bidirectional", 2, 5, 3, 4, 2, true, true, 0.3},
                      StackCase{"one_step", 2, 1, 3, 4, 2, true, false, 0.0},
                      // Above the size where the time loop splits over threads (when there are two)
                      // and where backward uses transposed weight copies (B·T ≥ 64).
                      StackCase{"threaded_split", 4, 16, 16, 80, 1, false, false, 0.0},
                      StackCase{"threaded_bidirectional", 4, 16, 16, 64, 2, true, true, 0.3}),
    [](const ::testing::TestParamInfo<StackCase>& info) { return std::string(info.param.name); });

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

TEST(Lstm, SecondOrderThroughTheFusedLayerNamesTheOp) {
  Generator g(2);
  LSTM lstm(3, 4, g, {.num_layers = 2, .dtype = f64});
  Var x = leaf(randn(g, {2, 5, 3}));
  Var gx = grad({sum(square(lstm(x)))}, {x}, {}, {.create_graph = true})[0];
  std::string msg = error_of([&] { grad({sum(square(gx))}, {x}); });
  EXPECT_NE(msg.find("lstm_fused"), std::string::npos) << msg;
  lstm.set_impl(RecurrentImpl::composite);
  gx = grad({sum(square(lstm(x)))}, {x}, {}, {.create_graph = true})[0];
  EXPECT_NO_THROW(grad({sum(square(gx))}, {x}));
}

TEST(BiLstm, ReverseDirectionIsAnLstmOnTheReversedSequence) {
  const std::int64_t B = 2, T = 6, In = 3, H = 4;
  Generator g(9);
  BiLSTM bi(In, H, g, {.dtype = f64});
  LSTM uni(In, H, g, {.dtype = f64});
  uni.cell(0).load_state_dict(bi.cell(0, 1).state_dict());  // the reverse direction's weights
  Tensor x = randn(g, {B, T, In});
  std::vector<std::int64_t> rev;
  for (std::int64_t t = T - 1; t >= 0; --t) rev.push_back(t);
  EXPECT_EQ(bi.describe(), "BiLSTM(3 -> 8)");
  EXPECT_EQ(bi.named_parameters()[4].first, "0_reverse.w_ih");
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    bi.set_impl(impl);
    uni.set_impl(impl);
    Tensor both = bi(Var(x)).value();
    ASSERT_EQ(both.shape(), (Shape{B, T, 2 * H}));
    Tensor want = index_select(uni(Var(index_select(x, 1, rev))).value(), 1, rev);
    EXPECT_LE(max_abs_diff(slice(both, 2, H, 2 * H), want), 1e-14);
    // The forward half is the plain LSTM with the forward weights.
    uni.cell(0).load_state_dict(bi.cell(0, 0).state_dict());
    EXPECT_LE(max_abs_diff(slice(both, 2, 0, H), uni(Var(x)).value()), 1e-14);
    uni.cell(0).load_state_dict(bi.cell(0, 1).state_dict());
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

TEST(Lstm, StatesChainAcrossCallsAndDefaultToZeros) {
  const std::int64_t B = 2, T = 8, In = 3, H = 4;
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    Generator g(12);
    LSTM lstm(In, H, g, {.num_layers = 2, .residual = true, .impl = impl, .dtype = f64});
    Tensor xs = randn(g, {B, T, In});
    Var x(xs);
    Tensor whole = lstm(x).value();
    // Zeros given explicitly are the default.
    std::vector<LSTMState> zeros(2, {Var(Tensor::zeros({B, H}, f64)), Var(Tensor::zeros({B, H}, f64))});
    LSTMResult from_zeros = lstm.forward(x, zeros);
    EXPECT_LE(max_abs_diff(from_zeros.output.value(), whole), 1e-15);
    // Running the first 5 steps, then the last 3 from the final states, is the whole run.
    LSTMResult first = lstm.forward(Var(slice(xs, 1, 0, 5)), {});
    LSTMResult second = lstm.forward(Var(slice(xs, 1, 5, T)), first.final);
    EXPECT_LE(max_abs_diff(concat({first.output.value(), second.output.value()}, 1), whole), 1e-14);
    // The final h of the last layer is its output at the last step (before the residual:
    // layer 1's output there is h + its input, so compare layer 0, which has no residual).
    ASSERT_EQ(first.final.size(), 2u);
    EXPECT_EQ(first.final[0].h.shape(), (Shape{B, H}));
    EXPECT_EQ(first.final[0].c.shape(), (Shape{B, H}));
    std::vector<RecurrentWeights> w = lstm.weights();
    Var y0 = recurrent_stack<LSTMCell>(Var(slice(xs, 1, 0, 5)), std::span(w).subspan(0, 1), {}, {.impl = impl}, false).output;
    EXPECT_LE(max_abs_diff(first.final[0].h.value(), reshape(slice(y0, 1, 4, 5), {B, H}).value()), 1e-15);
  }
}

TEST(BiLstm, FinalStateOfTheReverseDirectionIsAtTimeZero) {
  const std::int64_t B = 2, T = 5, In = 3, H = 4;
  Generator g(13);
  BiLSTM bi(In, H, g, {.dtype = f64});
  Var x(randn(g, {B, T, In}));
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    bi.set_impl(impl);
    LSTMResult r = bi.forward(x, {});
    ASSERT_EQ(r.final.size(), 2u);
    EXPECT_LE(max_abs_diff(r.final[0].h.value(), reshape(slice(slice(r.output, 1, T - 1, T), 2, 0, H), {B, H}).value()), 0.0);
    EXPECT_LE(max_abs_diff(r.final[1].h.value(), reshape(slice(slice(r.output, 1, 0, 1), 2, H, 2 * H), {B, H}).value()), 0.0);
  }
}

TEST(Lstm, ShapeErrorsNameTheLayerAndTheShapes) {
  Generator g(1);
  LSTM lstm(3, 4, g, {.num_layers = 2});
  std::string msg = error_of([&] { lstm(Var(Tensor::zeros({2, 5, 7}))); });
  EXPECT_NE(msg.find("[LSTM]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[B, T, 3]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5, 7]"), std::string::npos) << msg;
  msg = error_of([&] { lstm(Var(Tensor::zeros({2, 3}))); });
  EXPECT_NE(msg.find("[2, 3]"), std::string::npos) << msg;
  msg = error_of([&] { lstm.forward(Var(Tensor::zeros({2, 5, 3})), {LSTMState{}}); });
  EXPECT_NE(msg.find("expected 2 initial states"), std::string::npos) << msg;
  msg = error_of([&] {
    lstm.forward(Var(Tensor::zeros({2, 5, 3})), {LSTMState{}, LSTMState{Var(Tensor::zeros({3, 4})), Var()}});
  });
  EXPECT_NE(msg.find("[LSTM]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("initial 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 4]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[3, 4]"), std::string::npos) << msg;
  BiLSTM bi(3, 4, g);
  msg = error_of([&] { bi(Var(Tensor::zeros({2, 5, 4}))); });
  EXPECT_NE(msg.find("[BiLSTM]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5, 4]"), std::string::npos) << msg;
}

TEST(Lstm, StackedParametersAreNamedPerLayerAndDirection) {
  Generator g(1);
  BiLSTM bi(34, 128, g, {.num_layers = 2, .dropout = 0.3});
  std::vector<std::string> want = {"0.w_ih", "0.w_hh", "0.b_ih", "0.b_hh", "0_reverse.w_ih", "0_reverse.w_hh",
                                   "0_reverse.b_ih", "0_reverse.b_hh", "1.w_ih", "1.w_hh", "1.b_ih", "1.b_hh",
                                   "1_reverse.w_ih", "1_reverse.w_hh", "1_reverse.b_ih", "1_reverse.b_hh"};
  auto params = bi.named_parameters();
  ASSERT_EQ(params.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(params[i].first, want[i]);
  EXPECT_EQ(bi.cell(1, 0).w_ih().shape(), (Shape{256, 512}));  // layer 1 reads both directions
  EXPECT_EQ(bi.describe(), "BiLSTM(34 -> 256, 2 layers, dropout 0.3)");
}

}  // namespace
}  // namespace mograd
