// What every cell must do the same way, tested once for LSTMCell and GRUCell (typed tests)
// and for the stacks built from them: parameters named and bounded like PyTorch's, fused
// against composite (values and every gradient, float64: one step, a feedback loop, whole
// stacks with initial and final states and dropout), deferred weight gradients, the
// first-order-only error naming the fused node, the reverse direction, chained states and
// shape errors. What is the cell's own (its equations written out, the LSTM's threads) is in
// test_lstm.cpp and test_gru.cpp.
#include <gtest/gtest.h>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/gru.h"
#include "layers/lstm.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "tests/layers/recurrent_test_support.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using namespace recurrent_test;
using test::error_of;

// What the tests need to know of a cell besides its interface.
template <class Cell> struct Kind;
template <> struct Kind<LSTMCell> {
  using Stack = LSTM;
  static constexpr const char* name = "LSTM";
  static constexpr std::int64_t gates = 4;
  static constexpr const char *cell_op = "lstm_cell_fused", *layer_op = "lstm_fused";
  static LSTMState random_state(Generator& g, std::int64_t B, std::int64_t H) {
    return {leaf(randn(g, {B, H}, 0.5)), leaf(randn(g, {B, H}, 0.5))};
  }
  static std::vector<Var> parts(const LSTMState& s) { return {s.h, s.c}; }
  static LSTMState zeros(std::int64_t B, std::int64_t H) {
    return {Var(Tensor::zeros({B, H}, f64)), Var(Tensor::zeros({B, H}, f64))};
  }
};
template <> struct Kind<GRUCell> {
  using Stack = GRU;
  static constexpr const char* name = "GRU";
  static constexpr std::int64_t gates = 3;
  static constexpr const char *cell_op = "gru_fused", *layer_op = "gru_fused";
  static GRUState random_state(Generator& g, std::int64_t B, std::int64_t H) { return {leaf(randn(g, {B, H}, 0.5))}; }
  static std::vector<Var> parts(const GRUState& s) { return {s.h}; }
  static GRUState zeros(std::int64_t B, std::int64_t H) { return {Var(Tensor::zeros({B, H}, f64))}; }
};

template <class Cell> Var flat(const typename Cell::State& s) { return concat(Kind<Cell>::parts(s), 1); }

template <class Cell> class RecurrentCellTest : public ::testing::Test {};
struct CellNames {
  template <class Cell> static std::string GetName(int) { return std::string(Kind<Cell>::name) + "Cell"; }
};
using Cells = ::testing::Types<LSTMCell, GRUCell>;
TYPED_TEST_SUITE(RecurrentCellTest, Cells, CellNames);

// ---------------------------------------------------------------------------------------
// One step

TYPED_TEST(RecurrentCellTest, ParametersAreNamedShapedAndBoundedLikePytorch) {
  Generator g(1);
  TypeParam cell(3, 16, g);
  const std::int64_t G = Kind<TypeParam>::gates;
  std::vector<std::pair<std::string, Shape>> want = {{"w_ih", {3, G * 16}}, {"w_hh", {16, G * 16}}, {"b_ih", {G * 16}},
                                                     {"b_hh", {G * 16}}};
  auto params = cell.named_parameters();
  ASSERT_EQ(params.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(params[i].first, want[i].first);
    EXPECT_EQ(params[i].second.shape(), want[i].second);
    for (double v : params[i].second.value().to_vector()) EXPECT_LE(std::abs(v), 0.25);  // 1/√16
  }
  EXPECT_EQ(cell.describe(), std::string(Kind<TypeParam>::name) + "Cell(3 -> 16)");
}

TYPED_TEST(RecurrentCellTest, FusedMatchesCompositeValuesAndGradients) {
  Generator g(5);
  TypeParam cell(3, 4, g, {.dtype = f64});
  Var x = leaf(randn(g, {2, 3}));
  const auto state = Kind<TypeParam>::random_state(g, 2, 4);
  std::vector<std::string> names, extra_names{"x"};
  std::vector<Var> extra{x};
  for (const Var& v : Kind<TypeParam>::parts(state)) {
    extra.push_back(v);
    extra_names.push_back("state " + std::to_string(extra.size() - 1));
  }
  std::vector<Var> leaves = leaves_of(cell, names, extra, extra_names);
  auto run = [&](RecurrentImpl impl, bool with_state) {
    cell.set_impl(impl);
    return evaluate([&] { return flat<TypeParam>(with_state ? cell(x, state) : cell(x)); }, leaves);
  };
  for (bool with_state : {true, false}) {
    SCOPED_TRACE(with_state ? "with state" : "zero state");
    expect_same(run(RecurrentImpl::fused, with_state), run(RecurrentImpl::composite, with_state), 1e-12, names);
  }
}

// The cleaner's loop: the output of a step is the next step's input; the loss sums h·h.
template <class Cell> Var feedback_loss(Cell& cell, const Var& x0) {
  Var x = x0, total;
  typename Cell::State s;
  for (int step = 0; step < 6; ++step) {
    s = cell(x, s);
    x = s.h;
    total = total.defined() ? total + sum(s.h * s.h) : sum(s.h * s.h);
  }
  return total;
}

TYPED_TEST(RecurrentCellTest, FeedbackLoopFusedMatchesComposite) {
  Generator g(8);
  TypeParam cell(4, 4, g, {.dtype = f64});
  Var x0 = leaf(randn(g, {3, 4}));
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(cell, names, {x0}, {"x0"});
  auto run = [&](RecurrentImpl impl) {
    cell.set_impl(impl);
    return evaluate([&] { return feedback_loss(cell, x0); }, leaves);
  };
  expect_same(run(RecurrentImpl::fused), run(RecurrentImpl::composite), 1e-12, names);
}

// backward() takes the fused cell's weight gradients as factors and multiplies them after
// the pass (GradContext::defer_outer); they must equal the per-step ones grad() returns,
// and add to what .grad already holds.
TYPED_TEST(RecurrentCellTest, DeferredWeightGradientsOfALoopEqualThePerStepOnes) {
  Generator g(8);
  TypeParam cell(4, 4, g, {.dtype = f64});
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

TYPED_TEST(RecurrentCellTest, SecondOrderThroughTheFusedCellNamesTheOp) {
  Generator g(2);
  TypeParam cell(3, 4, g, {.dtype = f64});
  Var x = leaf(randn(g, {2, 3}));
  const auto state = Kind<TypeParam>::random_state(g, 2, 4);
  Var gx = grad({sum(square(cell(x, state).h))}, {x}, {}, {.create_graph = true})[0];
  std::string msg = error_of([&] { grad({sum(square(gx))}, {x}); });
  EXPECT_NE(msg.find(Kind<TypeParam>::cell_op), std::string::npos) << msg;
  EXPECT_NE(msg.find("first-order"), std::string::npos) << msg;
  // The composite cell is the route for gradients of gradients.
  cell.set_impl(RecurrentImpl::composite);
  gx = grad({sum(square(cell(x, state).h))}, {x}, {}, {.create_graph = true})[0];
  EXPECT_NO_THROW(grad({sum(square(gx))}, {x}));
}

TYPED_TEST(RecurrentCellTest, ShapeErrorsNameTheCellAndTheShapes) {
  Generator g(1);
  TypeParam cell(3, 4, g);
  const std::string who = "[" + std::string(Kind<TypeParam>::name) + "Cell]";
  std::string msg = error_of([&] { cell(Var(Tensor::zeros({2, 5}))); });
  EXPECT_NE(msg.find(who), std::string::npos) << msg;
  EXPECT_NE(msg.find("[B, 3]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5]"), std::string::npos) << msg;
  typename TypeParam::State bad;
  bad.h = Var(Tensor::zeros({2, 5}));
  msg = error_of([&] { cell(Var(Tensor::zeros({2, 3})), bad); });
  EXPECT_NE(msg.find(who), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 4]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5]"), std::string::npos) << msg;
}

// ---------------------------------------------------------------------------------------
// Stacks

TYPED_TEST(RecurrentCellTest, StackSecondOrderThroughTheFusedLayerNamesTheOp) {
  Generator g(2);
  typename Kind<TypeParam>::Stack rnn(3, 4, g, {.num_layers = 2, .dtype = f64});
  Var x = leaf(randn(g, {2, 5, 3}));
  Var gx = grad({sum(square(rnn(x)))}, {x}, {}, {.create_graph = true})[0];
  std::string msg = error_of([&] { grad({sum(square(gx))}, {x}); });
  EXPECT_NE(msg.find(Kind<TypeParam>::layer_op), std::string::npos) << msg;
  rnn.set_impl(RecurrentImpl::composite);
  gx = grad({sum(square(rnn(x)))}, {x}, {}, {.create_graph = true})[0];
  EXPECT_NO_THROW(grad({sum(square(gx))}, {x}));
}

TYPED_TEST(RecurrentCellTest, ReverseDirectionIsTheStackOnTheReversedSequence) {
  const std::int64_t B = 2, T = 6, In = 3, H = 4;
  using Stack = typename Kind<TypeParam>::Stack;
  Generator g(9);
  Stack bi(In, H, g, {.bidirectional = true, .dtype = f64}), uni(In, H, g, {.dtype = f64});
  Tensor x = randn(g, {B, T, In});
  const std::vector<std::int64_t> rev = reversed_time(T);
  EXPECT_EQ(bi.named_parameters()[4].first, "0_reverse.w_ih");
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    bi.set_impl(impl);
    uni.set_impl(impl);
    Tensor both = bi(Var(x)).value();
    ASSERT_EQ(both.shape(), (Shape{B, T, 2 * H}));
    uni.cell(0).load_state_dict(bi.cell(0, 1).state_dict());  // the reverse direction's weights
    Tensor want = index_select(uni(Var(index_select(x, 1, rev))).value(), 1, rev);
    EXPECT_LE(max_abs_diff(slice(both, 2, H, 2 * H), want), 1e-14);
    // The forward half is the plain stack with the forward weights.
    uni.cell(0).load_state_dict(bi.cell(0, 0).state_dict());
    EXPECT_LE(max_abs_diff(slice(both, 2, 0, H), uni(Var(x)).value()), 1e-14);
    // The final states: the forward direction's at time T − 1, the reverse one's at time 0.
    auto r = bi.forward(Var(x), {});
    ASSERT_EQ(r.final.size(), 2u);
    EXPECT_LE(max_abs_diff(r.final[0].h.value(), slice(slice(both, 1, T - 1, T), 2, 0, H).reshape({B, H})), 0.0);
    EXPECT_LE(max_abs_diff(r.final[1].h.value(), slice(slice(both, 1, 0, 1), 2, H, 2 * H).reshape({B, H})), 0.0);
  }
}

TYPED_TEST(RecurrentCellTest, StatesChainAcrossCallsAndDefaultToZeros) {
  const std::int64_t B = 2, T = 8, In = 3, H = 4;
  for (RecurrentImpl impl : {RecurrentImpl::fused, RecurrentImpl::composite}) {
    Generator g(12);
    typename Kind<TypeParam>::Stack rnn(In, H, g, {.num_layers = 2, .residual = true, .impl = impl, .dtype = f64});
    Tensor xs = randn(g, {B, T, In});
    Tensor whole = rnn(Var(xs)).value();
    // Zeros given explicitly are the default.
    std::vector<typename TypeParam::State> zeros(2, Kind<TypeParam>::zeros(B, H));
    EXPECT_LE(max_abs_diff(rnn.forward(Var(xs), zeros).output.value(), whole), 1e-15);
    // Running the first 5 steps, then the last 3 from the final states, is the whole run.
    auto first = rnn.forward(Var(slice(xs, 1, 0, 5)), {});
    auto second = rnn.forward(Var(slice(xs, 1, 5, T)), first.final);
    EXPECT_LE(max_abs_diff(concat({first.output.value(), second.output.value()}, 1), whole), 1e-14);
    // The final h of layer 0 (no residual: in ≠ H) is its output at the last step.
    ASSERT_EQ(first.final.size(), 2u);
    for (const Var& part : Kind<TypeParam>::parts(first.final[0])) EXPECT_EQ(part.shape(), (Shape{B, H}));
    std::vector<RecurrentWeights> w = rnn.weights();
    Var y0 = recurrent_stack<TypeParam>(Var(slice(xs, 1, 0, 5)), std::span(w).subspan(0, 1), {}, {.impl = impl}, false).output;
    EXPECT_LE(max_abs_diff(first.final[0].h.value(), reshape(slice(y0, 1, 4, 5), {B, H}).value()), 1e-15);
  }
}

TYPED_TEST(RecurrentCellTest, StackShapeErrorsNameTheLayerAndTheShapes) {
  Generator g(1);
  using Stack = typename Kind<TypeParam>::Stack;
  const std::string name = Kind<TypeParam>::name;
  Stack rnn(3, 4, g, {.num_layers = 2});
  std::string msg = error_of([&] { rnn(Var(Tensor::zeros({2, 5, 7}))); });
  EXPECT_NE(msg.find("[" + name + "]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[B, T, 3]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5, 7]"), std::string::npos) << msg;
  msg = error_of([&] { rnn(Var(Tensor::zeros({2, 3}))); });
  EXPECT_NE(msg.find("[2, 3]"), std::string::npos) << msg;
  msg = error_of([&] { rnn.forward(Var(Tensor::zeros({2, 5, 3})), {typename TypeParam::State{}}); });
  EXPECT_NE(msg.find("expected 2 initial states"), std::string::npos) << msg;
  typename TypeParam::State bad;
  bad.h = Var(Tensor::zeros({3, 4}));
  msg = error_of([&] { rnn.forward(Var(Tensor::zeros({2, 5, 3})), {typename TypeParam::State{}, bad}); });
  EXPECT_NE(msg.find("[" + name + "]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("initial 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 4]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[3, 4]"), std::string::npos) << msg;
  Stack bi(3, 4, g, {.bidirectional = true});
  msg = error_of([&] { bi(Var(Tensor::zeros({2, 5, 4}))); });
  EXPECT_NE(msg.find("[Bi" + name + "]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5, 4]"), std::string::npos) << msg;
}

TYPED_TEST(RecurrentCellTest, StackedParametersAreNamedPerLayerAndDirection) {
  Generator g(1);
  using Stack = typename Kind<TypeParam>::Stack;
  const std::string name = Kind<TypeParam>::name;
  Stack bi(34, 128, g, {.num_layers = 2, .bidirectional = true, .dropout = 0.3});
  std::vector<std::string> want;
  for (const char* cell : {"0.", "0_reverse.", "1.", "1_reverse."})
    for (const char* w : {"w_ih", "w_hh", "b_ih", "b_hh"}) want.push_back(std::string(cell) + w);
  auto params = bi.named_parameters();
  ASSERT_EQ(params.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(params[i].first, want[i]);
  // Layer 1 reads both directions.
  EXPECT_EQ(bi.cell(1, 0).w_ih().shape(), (Shape{256, Kind<TypeParam>::gates * 128}));
  EXPECT_EQ(bi.describe(), "Bi" + name + "(34 -> 256, 2 layers, dropout 0.3)");
}

// A stack run in both implementations, with initial states, final states and dropout (each
// run draws its masks from a generator with the same seed), then without states.
struct StackCase {
  const char* name;
  std::int64_t B, T, in, H, layers;
  bool bidirectional, residual;
  double dropout;
};

template <class Cell> void expect_fused_matches_composite(const StackCase& p) {
  Generator g(21);
  Generator dropout_a(4), dropout_b(4);
  typename Kind<Cell>::Stack rnn(p.in, p.H, g,
                                 {.num_layers = p.layers, .bidirectional = p.bidirectional, .dropout = p.dropout,
                                  .residual = p.residual, .dtype = f64, .dropout_generator = &dropout_a});
  const std::int64_t D = p.bidirectional ? 2 : 1;
  Var x = leaf(randn(g, {p.B, p.T, p.in}));
  std::vector<typename Cell::State> initial;
  std::vector<Var> extra{x};
  std::vector<std::string> extra_names{"x"};
  for (std::int64_t k = 0; k < p.layers * D; ++k) {
    initial.push_back(Kind<Cell>::random_state(g, p.B, p.H));
    for (const Var& v : Kind<Cell>::parts(initial.back())) {
      extra.push_back(v);
      extra_names.push_back("state " + std::to_string(k) + "." + std::to_string(extra.size() - 1));
    }
  }
  std::vector<std::string> names;
  std::vector<Var> leaves = leaves_of(rnn, names, extra, extra_names);
  auto run = [&](RecurrentImpl impl, bool with_states) {
    dropout_a = dropout_b;  // the same masks for every run: a generator in the same state
    rnn.set_impl(impl);
    return evaluate([&] {
      if (!with_states) return rnn(x);
      auto r = rnn.forward(x, initial);
      std::vector<Var> parts{reshape(r.output, {p.B, -1})};
      for (const auto& s : r.final) parts.push_back(flat<Cell>(s));
      return concat(parts, 1);
    }, leaves);
  };
  for (bool with_states : {true, false}) {
    SCOPED_TRACE(with_states ? "initial and final states" : "plain forward");
    expect_same(run(RecurrentImpl::fused, with_states), run(RecurrentImpl::composite, with_states), 1e-10, names);
  }
}

const auto kStackCases = ::testing::Values(
    StackCase{"one_layer", 2, 5, 3, 4, 1, false, false, 0.0},
    StackCase{"two_layers_residual_dropout", 3, 7, 3, 5, 2, false, true, 0.3},
    StackCase{"residual_everywhere", 2, 6, 5, 5, 3, false, true, 0.0},
    StackCase{"bidirectional", 2, 5, 3, 4, 2, true, true, 0.3}, StackCase{"one_step", 2, 1, 3, 4, 2, true, false, 0.0},
    // Above the size where the LSTM's time loop splits over threads (when there are two) and
    // where its backward uses transposed weight copies (B·T ≥ 64).
    StackCase{"threaded_split", 4, 16, 16, 80, 1, false, false, 0.0},
    StackCase{"threaded_bidirectional", 4, 16, 16, 64, 2, true, true, 0.3});
const auto kCaseName = [](const ::testing::TestParamInfo<StackCase>& info) { return std::string(info.param.name); };

class LstmStack : public ::testing::TestWithParam<StackCase> {};
TEST_P(LstmStack, FusedMatchesCompositeValuesAndAllGradients) { expect_fused_matches_composite<LSTMCell>(GetParam()); }
INSTANTIATE_TEST_SUITE_P(Shapes, LstmStack, kStackCases, kCaseName);

class GruStack : public ::testing::TestWithParam<StackCase> {};
TEST_P(GruStack, FusedMatchesCompositeValuesAndAllGradients) { expect_fused_matches_composite<GRUCell>(GetParam()); }
INSTANTIATE_TEST_SUITE_P(Shapes, GruStack, kStackCases, kCaseName);

}  // namespace
}  // namespace mograd
