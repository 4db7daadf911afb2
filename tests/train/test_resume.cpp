// Resuming from a checkpoint continues exactly the trajectory an uninterrupted run follows:
// same losses, bit for bit, at the same thread count.
#include <gtest/gtest.h>

#include <filesystem>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/linear.h"
#include "layers/losses.h"
#include "optim/adam.h"
#include "train/io/checkpoint.h"

namespace mograd {
namespace {

// A two-layer regressor whose training draws its batches (and a dropout-like input mask)
// from the generator, so the generator's state is part of what must be restored.
class Tiny : public Module {
 public:
  explicit Tiny(Generator& init) : a(register_module("a", std::make_shared<Linear>(3, 8, init))),
                                   b(register_module("b", std::make_shared<Linear>(8, 2, init))) {}
  std::string describe() const override { return "Tiny"; }
  Var forward(const Var& x) { return b->forward(tanh(a->forward(x))); }
  std::shared_ptr<Linear> a, b;
};

struct Training {
  Generator init;
  Tiny model;
  Adam opt;
  Generator data;
  explicit Training(std::uint64_t init_seed) : init(init_seed), model(init), opt(model.named_parameters()), data(77) {}

  double step() {
    Tensor x = rand_normal({16, 3}, 0, 1, data);
    Tensor keep = rand_bernoulli({16, 3}, 0.8, data);
    Tensor y = rand_normal({16, 2}, 0, 0.1, data);
    opt.zero_grad();
    Var loss = mse_loss(model.forward(Var(x) * Var(keep)), Var(y));
    backward(loss);
    opt.step();
    return loss.item();
  }
};

TEST(Resume, ContinuesTheUninterruptedTrajectoryBitForBit) {
  const int total = 20, cut = 8;
  Training straight(1);
  std::vector<double> expected;
  for (int i = 0; i < total; ++i) expected.push_back(straight.step());

  std::string path = (std::filesystem::temp_directory_path() / ("mograd_resume_" + std::to_string(::getpid()) + ".h5")).string();
  {
    Training first(1);
    for (int i = 0; i < cut; ++i) ASSERT_EQ(first.step(), expected[i]);
    Checkpoint c;
    c.model = "tiny";
    c.weights = first.model.state_dict();
    c.optimizer = first.opt.state_dict();
    c.step = cut;
    c.rng = first.data.state();
    save_checkpoint(path, c);
  }
  Training resumed(999);  // other initial weights and a fresh generator: all of it must come from the file
  Checkpoint c = load_checkpoint(path, "tiny");
  load_weights(resumed.model, c, path);
  resumed.opt.load_state_dict(c.optimizer);
  resumed.data.set_state(*c.rng);
  EXPECT_EQ(c.step, cut);
  for (int i = cut; i < total; ++i) EXPECT_EQ(resumed.step(), expected[i]) << "step " << i;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace mograd
