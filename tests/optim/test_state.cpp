// What step() leaves alone, checkpoints of optimizer state, and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "optim/adam.h"
#include "optim/sgd.h"
#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"
#include "tensor/random.h"
#include "tests/optim/optim_test_util.h"

namespace mograd {
namespace {

using test::bit_equal;
using test::clone_state;
using test::param;
using test::set_grad;

using Factory = std::function<std::unique_ptr<Optimizer>(NamedParameters)>;

struct Named {
  const char* name;
  Factory make;
};

std::vector<Named> optimizers() {
  return {
      {"sgd", [](NamedParameters p) { return std::make_unique<SGD>(std::move(p), SGDOptions{.lr = 0.05}); }},
      {"sgd_momentum",
       [](NamedParameters p) {
         return std::make_unique<SGD>(std::move(p), SGDOptions{.lr = 0.05, .momentum = 0.9, .nesterov = true, .weight_decay = 1e-3});
       }},
      {"adam", [](NamedParameters p) { return std::make_unique<Adam>(std::move(p), AdamOptions{.lr = 1e-2, .weight_decay = 1e-3}); }},
      {"adamw", [](NamedParameters p) { return std::make_unique<AdamW>(std::move(p), AdamWOptions{.lr = 1e-2}); }},
  };
}

// --- parameters step() must not touch ------------------------------------------------------

class Leaf : public Module {
 public:
  explicit Leaf(double init) { w_ = &register_parameter("w", Tensor::full({3}, init, Dtype::f64)); }
  std::string describe() const override { return "Leaf"; }
  Var& w() { return *w_; }

 private:
  Var* w_;
};

class Tree : public Module {
 public:
  Tree() {
    enc = register_module("enc", std::make_shared<Leaf>(1.0));
    dec = register_module("dec", std::make_shared<Leaf>(2.0));
  }
  std::string describe() const override { return "Tree"; }
  std::shared_ptr<Leaf> enc, dec;
};

TEST(Optimizer, LeavesFrozenAndUngraddedParametersUntouched) {
  for (const Named& o : optimizers()) {
    SCOPED_TRACE(o.name);
    Tree tree;
    Var unused = param({5.0, 6.0}, {2});  // requires grad, never reached by the loss
    NamedParameters ps = tree.named_parameters();
    ps.emplace_back("unused", unused);
    std::unique_ptr<Optimizer> opt = o.make(ps);

    // 1. The encoder frozen before the forward pass: it gets no gradient at all.
    tree.enc->requires_grad(false);
    opt->zero_grad();
    backward(sum(tree.enc->w() * square(tree.dec->w())));
    EXPECT_FALSE(tree.enc->w().grad().defined());
    opt->step();
    EXPECT_EQ(tree.enc->w().value().to_vector(), (std::vector<double>{1, 1, 1}));
    EXPECT_NE(tree.dec->w().value().to_vector(), (std::vector<double>{2, 2, 2}));
    EXPECT_EQ(unused.value().to_vector(), (std::vector<double>{5, 6}));

    // 2. Frozen after its gradient was computed: a stale gradient does not move it either.
    tree.enc->requires_grad(true);
    opt->zero_grad();
    backward(sum(tree.enc->w() * square(tree.dec->w())));
    EXPECT_TRUE(tree.enc->w().grad().defined());
    tree.enc->requires_grad(false);
    opt->step();
    EXPECT_EQ(tree.enc->w().value().to_vector(), (std::vector<double>{1, 1, 1}));
    EXPECT_EQ(unused.value().to_vector(), (std::vector<double>{5, 6}));

    EXPECT_EQ(opt->parameter_steps("enc.w"), 0);
    EXPECT_EQ(opt->parameter_steps("unused"), 0);
    EXPECT_EQ(opt->parameter_steps("dec.w"), 2);
    EXPECT_EQ(opt->steps(), 2);
    for (const auto& [k, v] : opt->state_dict())
      if (k.ends_with(".enc.w") || k.ends_with(".unused")) {
        EXPECT_EQ(max_abs_diff(v, Tensor::zeros(v.shape(), v.dtype())), 0.0) << k;
      }
  }
}

TEST(Optimizer, ZeroGradDropsTheGradients) {
  Var w = param({1.0}, {1});
  Adam adam({{"w", w}});
  set_grad(w, {1.0});
  adam.zero_grad();
  EXPECT_FALSE(w.grad().defined());
  adam.step();  // nothing to do
  EXPECT_EQ(w.item(), 1.0);
}

TEST(Optimizer, StepRecordsNoGraph) {
  Var w = param({1.0, 2.0}, {2});
  Adam adam({{"w", w}});
  backward(sum(square(w)));
  adam.step();
  EXPECT_TRUE(w.is_leaf());
  EXPECT_TRUE(w.requires_grad());
}

// --- checkpoints ---------------------------------------------------------------------------

// A small regression with fresh data every step (seeded by the step number).
struct Problem {
  Var w, b;
  NamedParameters named() const { return {{"fc.w", w}, {"fc.b", b}}; }

  static Problem make() {
    Generator gen(7);
    return {Var(rand_normal({5, 3}, 0.0, 0.5, gen), true), Var(rand_normal({3}, 0.0, 0.5, gen), true)};
  }
  Problem clone() const { return {Var(w.value().clone(), true), Var(b.value().clone(), true)}; }

  void train_step(Optimizer& opt, int t) const {
    Generator gen(1000 + t);
    Var x(rand_normal({8, 5}, 0.0, 1.0, gen)), y(rand_normal({8, 3}, 0.0, 1.0, gen));
    opt.zero_grad();
    backward(mean(square(matmul(x, w) + b - y)));
    opt.step();
  }
};

TEST(Optimizer, StateRoundTripContinuesBitIdentically) {
  for (const Named& o : optimizers()) {
    SCOPED_TRACE(o.name);
    Problem a = Problem::make();
    std::unique_ptr<Optimizer> opt_a = o.make(a.named());
    for (int t = 0; t < 4; ++t) a.train_step(*opt_a, t);
    opt_a->set_lr(opt_a->lr() * 0.5);  // as a schedule would: the lr is part of the state

    // The checkpoint: parameters and optimizer state, copied.
    const Problem saved = a.clone();
    const StateDict state = clone_state(opt_a->state_dict());

    Problem b = saved.clone();
    std::unique_ptr<Optimizer> opt_b = o.make(b.named());
    opt_b->set_lr(123.0);
    opt_b->load_state_dict(state);
    EXPECT_EQ(opt_b->lr(), opt_a->lr());
    EXPECT_EQ(opt_b->steps(), 4);
    EXPECT_EQ(opt_b->parameter_steps("fc.w"), 4);
    for (const auto& [k, v] : opt_a->state_dict()) EXPECT_TRUE(bit_equal(v, opt_b->state_dict().at(k))) << k;

    for (int t = 4; t < 10; ++t) {
      a.train_step(*opt_a, t);
      b.train_step(*opt_b, t);
      ASSERT_TRUE(bit_equal(a.w.value(), b.w.value())) << "step " << t;
      ASSERT_TRUE(bit_equal(a.b.value(), b.b.value())) << "step " << t;
    }
    // And not by accident: restarting without the state diverges.
    Problem c = saved.clone();
    std::unique_ptr<Optimizer> opt_c = o.make(c.named());
    opt_c->set_lr(opt_a->lr());
    for (int t = 4; t < 10; ++t) c.train_step(*opt_c, t);
    if (std::string(o.name) != "sgd") {
      EXPECT_FALSE(bit_equal(a.w.value(), c.w.value()));
    }
  }
}

TEST(Optimizer, StateDictNames) {
  Problem p = Problem::make();
  Adam adam(p.named());
  std::vector<std::string> names;
  for (const auto& [k, v] : adam.state_dict()) names.push_back(k);
  EXPECT_EQ(names, (std::vector<std::string>{"adam.exp_avg.fc.b", "adam.exp_avg.fc.w", "adam.exp_avg_sq.fc.b",
                                             "adam.exp_avg_sq.fc.w", "adam.lr", "adam.step.fc.b", "adam.step.fc.w",
                                             "adam.steps"}));
  const StateDict s = adam.state_dict();
  EXPECT_EQ(s.at("adam.lr").rank(), 0);
  EXPECT_EQ(s.at("adam.lr").dtype(), Dtype::f64);
  EXPECT_EQ(s.at("adam.lr").item(), 1e-3);
  EXPECT_EQ(s.at("adam.exp_avg.fc.w").shape(), Shape({5, 3}));
  EXPECT_EQ(s.at("adam.exp_avg.fc.w").dtype(), Dtype::f32);
}

TEST(Optimizer, LoadStateDictNamesTheFirstMismatchAndChangesNothing) {
  Problem p = Problem::make();
  Adam adam(p.named());
  p.train_step(adam, 0);
  const StateDict good = clone_state(adam.state_dict());
  const StateDict before = clone_state(adam.state_dict());

  StateDict missing = good;
  missing.erase("adam.exp_avg_sq.fc.w");
  test::expect_error([&] { adam.load_state_dict(missing); }, {"[adam]", "'adam.exp_avg_sq.fc.w'", "missing"});

  StateDict wrong_shape = good;
  wrong_shape["adam.exp_avg.fc.w"] = Tensor::zeros({3, 5});
  test::expect_error([&] { adam.load_state_dict(wrong_shape); }, {"'adam.exp_avg.fc.w'", "[3, 5]", "[5, 3]"});

  StateDict wrong_dtype = good;
  wrong_dtype["adam.exp_avg.fc.b"] = Tensor::zeros({3}, Dtype::f64);
  test::expect_error([&] { adam.load_state_dict(wrong_dtype); }, {"'adam.exp_avg.fc.b'", "float64", "float32"});

  StateDict extra = good;
  extra["adam.exp_avg.fc.extra"] = Tensor::zeros({3});
  test::expect_error([&] { adam.load_state_dict(extra); }, {"'adam.exp_avg.fc.extra'", "not part"});

  StateDict bad_count = good;
  bad_count["adam.step.fc.w"] = state_scalar(2.5);
  test::expect_error([&] { adam.load_state_dict(bad_count); }, {"'adam.step.fc.w'", "2.5"});

  StateDict bad_lr = good;
  bad_lr["adam.lr"] = state_scalar(-1.0);
  test::expect_error([&] { adam.load_state_dict(bad_lr); }, {"'adam.lr'"});

  // A moment that is not finite, a negative mean of squares, more updates than steps: each
  // would poison the first step's weights while every gradient is finite.
  StateDict nan_moment = clone_state(good);
  nan_moment["adam.exp_avg.fc.w"].data<float>()[4] = NAN;
  test::expect_error([&] { adam.load_state_dict(nan_moment); },
                     {"'adam.exp_avg.fc.w'", "holds nan at element 4 of 15", "finite"});
  StateDict negative_square = clone_state(good);
  negative_square["adam.exp_avg_sq.fc.b"].data<float>()[1] = -2.0f;
  test::expect_error([&] { adam.load_state_dict(negative_square); },
                     {"'adam.exp_avg_sq.fc.b'", "holds -2 at element 1 of 3", ">= 0"});
  StateDict too_many = good;
  too_many["adam.step.fc.b"] = state_scalar(7.0);
  test::expect_error([&] { adam.load_state_dict(too_many); }, {"'adam.step.fc.b' holds 7", "'adam.steps' (1)"});
  // SGD's momentum may be negative, not NaN.
  SGD with_momentum(p.named(), {.momentum = 0.9});
  StateDict negative_momentum = clone_state(with_momentum.state_dict());
  negative_momentum["sgd.momentum_buffer.fc.b"].data<float>()[0] = -1.0f;
  with_momentum.load_state_dict(negative_momentum);
  negative_momentum["sgd.momentum_buffer.fc.b"].data<float>()[0] = INFINITY;
  test::expect_error([&] { with_momentum.load_state_dict(negative_momentum); },
                     {"'sgd.momentum_buffer.fc.b'", "holds inf"});

  // Another optimizer's state: the first of Adam's own names it lacks is reported.
  SGD sgd(p.named(), {.momentum = 0.9});
  test::expect_error([&] { adam.load_state_dict(sgd.state_dict()); }, {"'adam.exp_avg.fc.b'", "missing"});
  test::expect_error([&] { sgd.load_state_dict(good); }, {"[sgd]", "'sgd.lr'"});

  // A momentum-free SGD's state does not fit an SGD with momentum.
  SGD plain(p.named());
  test::expect_error([&] { sgd.load_state_dict(plain.state_dict()); }, {"'sgd.momentum_buffer.fc.b'", "missing"});

  for (const auto& [k, v] : adam.state_dict()) EXPECT_TRUE(bit_equal(v, before.at(k))) << k;
  EXPECT_EQ(adam.lr(), 1e-3);
}

TEST(Optimizer, LoadingItsOwnLiveStateDictIsANoOp) {
  Problem p = Problem::make();
  Adam adam(p.named());
  p.train_step(adam, 0);
  const StateDict before = clone_state(adam.state_dict());
  adam.load_state_dict(adam.state_dict());  // shares storage with the buffers
  for (const auto& [k, v] : adam.state_dict()) EXPECT_TRUE(bit_equal(v, before.at(k))) << k;
}

// --- determinism -----------------------------------------------------------------------------

TEST(Optimizer, UpdatesGiveTheSameBitsAtAnyThreadCount) {
  const int saved_threads = num_threads();
  const std::int64_t n = 3 * kParallelGrain + 123;  // several threads' worth, with a ragged end
  for (Dtype dtype : {Dtype::f32, Dtype::f64}) {
    for (const Named& o : optimizers()) {
      SCOPED_TRACE(std::string(o.name) + " " + std::string(dtype_name(dtype)));
      std::vector<Tensor> results;
      for (int threads : {1, 2, 3, 4}) {
        set_num_threads(threads);
        Generator gen(11);
        Var w(rand_normal({n}, 0.0, 1.0, gen, dtype), true);
        std::unique_ptr<Optimizer> opt = o.make({{"w", w}});
        for (int t = 0; t < 3; ++t) {
          set_grad(w, rand_normal({n}, 0.0, 1.0, gen, dtype));
          opt->step();
        }
        results.push_back(w.value().clone());
      }
      for (std::size_t i = 1; i < results.size(); ++i) EXPECT_TRUE(bit_equal(results[0], results[i])) << i + 1 << " threads";
    }
  }
  set_num_threads(saved_threads);
}

TEST(Optimizer, UpdatesAViewInPlace) {
  // A parameter may be a view into a larger buffer: only its own elements change.
  Tensor buffer = Tensor::from({1, 2, 3, 4, 5, 6}, {3, 2}, Dtype::f64);
  Var w(buffer.narrow_rows(1, 2), true);
  SGD sgd({{"w", w}}, {.lr = 1.0});
  set_grad(w, {1.0, 1.0});
  sgd.step();
  EXPECT_EQ(buffer.to_vector(), (std::vector<double>{1, 2, 2, 3, 5, 6}));
}

}  // namespace
}  // namespace mograd
