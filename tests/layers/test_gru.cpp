// GRUCell, GRU and BiGRU: the equations by hand, fused against composite (values and
// every gradient, float64), deferred weight gradients, first-order-only errors, reversal,
// states and error messages. What the stack does besides the cell (residual, dropout) is
// the LSTM's code and tested there (test_lstm.cpp); here it runs in the stack cases. The
// finite-difference checks are the registered cases (layers/recurrent_op_cases.cpp), the
// PyTorch parity tests/train/test_pytorch_parity.cpp.
#include <gtest/gtest.h>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/gru.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "tests/layers/recurrent_test_support.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using namespace recurrent_test;
using test::error_of;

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

TEST(GruCell, ParametersAreNamedShapedAndBoundedLikePytorch) {
  Generator g(1);
  GRUCell cell(3, 16, g);
  std::vector<std::pair<std::string, Shape>> want = {{"w_ih", {3, 48}}, {"w_hh", {16, 48}}, {"b_ih", {48}}, {"b_hh", {48}}};
  auto params = cell.named_parameters();
  ASSERT_EQ(params.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(params[i].first, want[i].first);
    EXPECT_EQ(params[i].second.shape(), want[i].second);
    for (double v : params[i].second.value().to_vector()) EXPECT_LE(std::abs(v), 0.25);  // 1/√16
  }
  EXPECT_EQ(cell.describe(), "GRUCell(3 -> 16)");
}

TEST(GruCell, FusedMatchesCompositeValuesAndGradients) {
  Generator g(5);
  GRUCell cell(3, 4, g, {.dtype = f64});
  Var x = leaf(randn(g, {2, 3})), h = leaf(randn(g, {2, 4}, 0.5));
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(cell, names, {x, h}, {"x", "h"});
  auto run = [&](RecurrentImpl impl, bool with_state) {
    cell.set_impl(impl);
    return evaluate([&] { return with_state ? cell(x, {h}).h : cell(x).h; }, leaves);
  };
  for (bool with_state : {true, false}) {
    SCOPED_TRACE(with_state ? "with state" : "zero state");
    expect_same(run(RecurrentImpl::fused, with_state), run(RecurrentImpl::composite, with_state), 1e-12, names);
  }
}

// A loop that feeds h back, summed into one loss.
Var feedback_loss(GRUCell& cell, const Var& x0) {
  Var x = x0, total;
  GRUState s;
  for (int step = 0; step < 6; ++step) {
    s = cell(x, s);
    x = s.h;
    total = total.defined() ? total + sum(s.h * s.h) : sum(s.h * s.h);
  }
  return total;
}

TEST(GruCell, FeedbackLoopFusedMatchesComposite) {
  Generator g(8);
  GRUCell cell(4, 4, g, {.dtype = f64});
  Var x0 = leaf(randn(g, {3, 4}));
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(cell, names, {x0}, {"x0"});
  auto run = [&](RecurrentImpl impl) {
    cell.set_impl(impl);
    return evaluate([&] { return feedback_loss(cell, x0); }, leaves);
  };
  expect_same(run(RecurrentImpl::fused), run(RecurrentImpl::composite), 1e-12, names);
}

// backward() takes W_hh's gradient as factors (GradContext::defer_outer); it must equal
// the per-step one grad() returns, and add to what .grad already holds.
TEST(GruCell, DeferredWeightGradientsOfALoopEqualThePerStepOnes) {
  Generator g(8);
  GRUCell cell(4, 4, g, {.dtype = f64});
  Var x0 = leaf(randn(g, {3, 4}));
  const std::vector<Var> params = cell.parameters();
  const std::vector<Var> expected = grad({feedback_loss(cell, x0)}, params);
  backward(feedback_loss(cell, x0));
  backward(feedback_loss(cell, x0));
  for (std::size_t i = 0; i < params.size(); ++i) {
    ASSERT_TRUE(params[i].grad().defined()) << i;
    EXPECT_LE(max_abs_diff(params[i].grad().value(), mul_scalar(expected[i].value(), 2.0)), 1e-12) << i;
  }
}

// The same over a whole bidirectional sequence: one gru_fused node per direction, W_hh's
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

TEST(GruCell, SecondOrderThroughTheFusedCellNamesTheOp) {
  Generator g(2);
  GRUCell cell(3, 4, g, {.dtype = f64});
  Var x = leaf(randn(g, {2, 3})), h = leaf(randn(g, {2, 4}));
  Var gx = grad({sum(square(cell(x, {h}).h))}, {x}, {}, {.create_graph = true})[0];
  std::string msg = error_of([&] { grad({sum(square(gx))}, {x}); });
  EXPECT_NE(msg.find("gru_fused"), std::string::npos) << msg;
  EXPECT_NE(msg.find("first-order"), std::string::npos) << msg;
  cell.set_impl(RecurrentImpl::composite);
  gx = grad({sum(square(cell(x, {h}).h))}, {x}, {}, {.create_graph = true})[0];
  EXPECT_NO_THROW(grad({sum(square(gx))}, {x}));
}

TEST(GruCell, ShapeErrorsNameTheLayerAndTheShapes) {
  Generator g(1);
  GRUCell cell(3, 4, g);
  std::string msg = error_of([&] { cell(Var(Tensor::zeros({2, 5}))); });
  EXPECT_NE(msg.find("[GRUCell]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[B, 3]"), std::string::npos) << msg;
  msg = error_of([&] { cell(Var(Tensor::zeros({2, 3})), {Var(Tensor::zeros({2, 5}))}); });
  EXPECT_NE(msg.find("[GRUCell]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 4]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5]"), std::string::npos) << msg;
}

// ---------------------------------------------------------------------------------------
// GRU over sequences

struct StackCase {
  const char* name;
  std::int64_t B, T, in, H, layers;
  bool bidirectional, residual;
  double dropout;
};

class GruStack : public ::testing::TestWithParam<StackCase> {};

TEST_P(GruStack, FusedMatchesCompositeValuesAndAllGradients) {
  const StackCase& p = GetParam();
  Generator g(21);
  Generator dropout_a(4), dropout_b(4);
  GRU gru(p.in, p.H, g,
          {.num_layers = p.layers, .bidirectional = p.bidirectional, .dropout = p.dropout, .residual = p.residual,
           .dtype = f64, .dropout_generator = &dropout_a});
  const std::int64_t D = p.bidirectional ? 2 : 1;
  Var x = leaf(randn(g, {p.B, p.T, p.in}));
  std::vector<GRUState> initial;
  std::vector<Var> extra{x};
  std::vector<std::string> extra_names{"x"};
  for (std::int64_t k = 0; k < p.layers * D; ++k) {
    initial.push_back({leaf(randn(g, {p.B, p.H}, 0.5))});
    extra.push_back(initial.back().h);
    extra_names.push_back("h0_" + std::to_string(k));
  }
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(gru, names, extra, extra_names);
  auto run = [&](RecurrentImpl impl, bool with_states) {
    dropout_a = dropout_b;  // the same masks for every run
    gru.set_impl(impl);
    return evaluate([&] {
      if (!with_states) return gru(x);
      GRUResult r = gru.forward(x, initial);
      std::vector<Var> parts{reshape(r.output, {p.B, -1})};
      for (const GRUState& s : r.final) parts.push_back(s.h);
      return concat(parts, 1);
    }, leaves);
  };
  for (bool with_states : {true, false}) {
    SCOPED_TRACE(with_states ? "initial and final states" : "plain forward");
    expect_same(run(RecurrentImpl::fused, with_states), run(RecurrentImpl::composite, with_states), 1e-10, names);
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, GruStack,
                         ::testing::Values(StackCase{"one_layer", 2, 5, 3, 4, 1, false, false, 0.0},
                                           StackCase{"two_layers_residual_dropout", 3, 7, 3, 5, 2, false, true, 0.3},
                                           StackCase{"bidirectional", 2, 5, 3, 4, 2, true, true, 0.3},
                                           StackCase{"one_step", 2, 1, 3, 4, 2, true, false, 0.0}),
                         [](const ::testing::TestParamInfo<StackCase>& info) { return std::string(info.param.name); });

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

TEST(BiGru, ReverseDirectionIsAGruOnTheReversedSequence) {
  const std::int64_t B = 2, T = 6, In = 3, H = 4;
  Generator g(9);
  BiGRU bi(In, H, g, {.dtype = f64});
  GRU uni(In, H, g, {.dtype = f64});
  Tensor x = randn(g, {B, T, In});
  std::vector<std::int64_t> rev;
  for (std::int64_t t = T - 1; t >= 0; --t) rev.push_back(t);
  EXPECT_EQ(bi.describe(), "BiGRU(3 -> 8)");
  EXPECT_EQ(bi.named_parameters()[4].first, "0_reverse.w_ih");
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    bi.set_impl(impl);
    uni.set_impl(impl);
    Tensor both = bi(Var(x)).value();
    ASSERT_EQ(both.shape(), (Shape{B, T, 2 * H}));
    uni.cell(0).load_state_dict(bi.cell(0, 1).state_dict());
    Tensor want = index_select(uni(Var(index_select(x, 1, rev))).value(), 1, rev);
    EXPECT_LE(max_abs_diff(slice(both, 2, H, 2 * H), want), 1e-14);
    uni.cell(0).load_state_dict(bi.cell(0, 0).state_dict());
    EXPECT_LE(max_abs_diff(slice(both, 2, 0, H), uni(Var(x)).value()), 1e-14);
    // The reverse direction's final state is at time 0.
    GRUResult r = bi.forward(Var(x), {});
    ASSERT_EQ(r.final.size(), 2u);
    EXPECT_LE(max_abs_diff(r.final[1].h.value(), slice(slice(both, 1, 0, 1), 2, H, 2 * H).reshape({B, H})), 0.0);
  }
}

TEST(Gru, StatesChainAcrossCallsAndDefaultToZeros) {
  const std::int64_t B = 2, T = 8, In = 3, H = 4;
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    Generator g(12);
    GRU gru(In, H, g, {.num_layers = 2, .residual = true, .impl = impl, .dtype = f64});
    Tensor xs = randn(g, {B, T, In});
    Tensor whole = gru(Var(xs)).value();
    std::vector<GRUState> zeros(2, {Var(Tensor::zeros({B, H}, f64))});
    EXPECT_LE(max_abs_diff(gru.forward(Var(xs), zeros).output.value(), whole), 1e-15);
    GRUResult first = gru.forward(Var(slice(xs, 1, 0, 5)), {});
    GRUResult second = gru.forward(Var(slice(xs, 1, 5, T)), first.final);
    EXPECT_LE(max_abs_diff(concat({first.output.value(), second.output.value()}, 1), whole), 1e-14);
    ASSERT_EQ(first.final.size(), 2u);
    EXPECT_EQ(first.final[0].h.shape(), (Shape{B, H}));
  }
}

TEST(Gru, ShapeErrorsNameTheLayerAndTheShapes) {
  Generator g(1);
  GRU gru(3, 4, g, {.num_layers = 2});
  std::string msg = error_of([&] { gru(Var(Tensor::zeros({2, 5, 7}))); });
  EXPECT_NE(msg.find("[GRU]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[B, T, 3]"), std::string::npos) << msg;
  msg = error_of([&] { gru.forward(Var(Tensor::zeros({2, 5, 3})), {GRUState{}}); });
  EXPECT_NE(msg.find("expected 2 initial states"), std::string::npos) << msg;
  msg = error_of([&] { gru.forward(Var(Tensor::zeros({2, 5, 3})), {GRUState{}, GRUState{Var(Tensor::zeros({3, 4}))}}); });
  EXPECT_NE(msg.find("initial 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[3, 4]"), std::string::npos) << msg;
  BiGRU bi(34, 128, g, {.num_layers = 2, .dropout = 0.3});
  EXPECT_EQ(bi.cell(1, 0).w_ih().shape(), (Shape{256, 384}));  // layer 1 reads both directions
  EXPECT_EQ(bi.describe(), "BiGRU(34 -> 256, 2 layers, dropout 0.3)");
  msg = error_of([&] { bi(Var(Tensor::zeros({2, 5, 4}))); });
  EXPECT_NE(msg.find("[BiGRU]"), std::string::npos) << msg;
}

}  // namespace
}  // namespace mograd
