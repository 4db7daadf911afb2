// Ch. 5's editing system learns: a small U-Net regressor trained for a few seconds on three
// simulated speakers predicts a fourth, unseen one better than the mean pose does; and the
// model file gives back the same animation.
#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "tests/support/synthetic_corpus.h"
#include "train/face/simulator.h"
#include "train/io/checkpoint.h"
#include "train/models/regressor_training.h"
#include "train/models/regressor_windows.h"

namespace mograd {
namespace {

Dataset speakers(int count, int takes) {
  return test::simulated_corpus(count, takes, [&](int s, int k, synth::SequenceSpec& spec) {
    spec.id = fmt::format("s{}_{}", s, k);
    spec.subject = fmt::format("s{}", s);
    spec.split = s + 1 == count ? "test" : "train";
    spec.sentences = 1;
    spec.noisy = false;
  });
}

// MSE of predicting `predicted` ([N, L, K] or broadcastable) for the targets.
double mse(const Tensor& predicted, const Tensor& targets) { return mean_all(square(sub(predicted, targets))).item(); }

class RegressorTraining : public test::TempDirTest {};

TEST_F(RegressorTraining, BeatsTheMeanPoseOnAnUnseenSpeaker) {
  const Dataset ds = speakers(4, 4);
  RegressorTrainOptions o;  // small enough to train in seconds: narrow nets, small batches
  o.architecture.widths = {8, 16};
  o.batch = 16;
  o.lr = 3e-3;
  o.epochs = 12;
  o.patience = 0;
  o.heldout = test_subjects(ds, "speech");
  ASSERT_EQ(o.heldout, std::vector<std::string>{"s3"});
  o.out = path("m.h5");
  o.quiet = true;
  const auto trained = train_editing_system(ds, o);
  const auto model = EditingSystem::load(o.out);

  const std::vector<Sequence> seen = with_subjects(group_sequences(ds, "speech"), o.heldout, false);
  const std::vector<Sequence> unseen = with_subjects(group_sequences(ds, "speech"), o.heldout, true);
  const EditingLayout& layout = model->layout();
  for (const GroupLayout& g : layout.groups) {
    if (g.group == FaceGroup::upper_face) continue;  // brows barely move in speech: the mean is already good
    const GroupWindows train = cut_group_windows(layout, g, seen, 64, 0.75);
    const GroupWindows test = cut_group_windows(layout, g, unseen, 64, 0.75);
    ASSERT_GT(test.size(), 0);
    const Tensor mean_pose = mean(train.targets, {0, 1}, true);
    Tensor predicted;
    {
      NoGradGuard no_grad;
      model->eval();
      predicted = model->net(g.group).run(Var(test.controls), EditingMethod::regressor).value();
    }
    const double ours = mse(predicted, test.targets), baseline = mse(mean_pose, test.targets);
    EXPECT_LT(ours, 0.6 * baseline) << face_group_name(g.group) << ": regressor " << ours << ", mean pose " << baseline;
  }

  // The file holds the same model: the same animation of a whole take, to the bit.
  const Tensor controls = layout.measure(unseen[0].clean);
  EXPECT_EQ(max_abs_diff(trained->animate(controls, EditingMethod::ours), model->animate(controls, EditingMethod::ours)), 0.0);
}

// --batches-per-epoch: every stage of every face group steps at most that many batches an
// epoch, where the whole epoch would take more.
TEST_F(RegressorTraining, BatchesPerEpochLimitsEveryStage) {
  const Dataset ds = speakers(2, 2);
  RegressorTrainOptions o;
  o.architecture.widths = {4, 8};
  o.batch = 2;
  o.epochs = 1;
  o.quiet = true;
  const auto steps = [&](const std::string& out, std::int64_t max_batches) {
    o.out = path(out + ".h5");
    o.max_batches_per_epoch = max_batches;
    train_editing_system(ds, o);
    std::vector<std::int64_t> per_stage;
    for (const char* group : {"eyelids", "upper_face", "lower_face"})
      for (const char* stage : {"regressor", "autoencoder"})
        per_stage.push_back(load_checkpoint(path(fmt::format("{}.runs/{}.{}.last.h5", out, group, stage))).step);
    return per_stage;
  };
  for (const std::int64_t s : steps("whole", 0)) EXPECT_GT(s, 2);
  for (const std::int64_t s : steps("limited", 2)) EXPECT_EQ(s, 2);
}

TEST_F(RegressorTraining, AHeldOutSubjectMustExist) {
  const Dataset ds = speakers(2, 2);
  RegressorTrainOptions o;
  o.heldout = {"nobody"};
  o.out = path("m.h5");
  EXPECT_NE(test::error_of([&] { train_editing_system(ds, o); }).find("held-out subject 'nobody' has no 'speech' sequence (subjects: s0, s1)"),
            std::string::npos);
}

}  // namespace
}  // namespace mograd
