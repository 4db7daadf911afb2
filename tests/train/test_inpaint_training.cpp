// Training the chapter 6 GAN end to end on the demo corpus's speech set: the run writes its
// checkpoint and a log with both losses and the penalty, and the checkpoint rebuilds
// both networks from the file alone (and a checkpoint whose config is bad or disagrees with
// its weights is an error naming the file).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <utility>
#include <vector>

#include "tests/support/brief_gan_training.h"
#include "tests/support/test_support.h"
#include "train/face/simulator.h"
#include "train/io/checkpoint.h"
#include "train/models/inpaint_training.h"

namespace mograd {
namespace {

class InpaintTraining : public test::TempDirTest {};

// L_marg by default where the guidance leaves the fill open, not under the controls, which
// determine it.
TEST(InpaintTrainingDefaults, MarginalWeightIsZeroOnlyUnderControlsGuidance) {
  EXPECT_DOUBLE_EQ(default_marginal_weight(InpaintGuide::controls), 0.0);
  for (InpaintGuide g : {InpaintGuide::none, InpaintGuide::keyframes, InpaintGuide::noisy, InpaintGuide::visemes})
    EXPECT_GT(default_marginal_weight(g), 0.0) << inpaint_guide_name(g);
}

TEST_F(InpaintTraining, WritesBothNetworksAndLogsBothLossesAndThePenalty) {
  const Dataset ds = synth::synthesize_preset("demo", 1);
  InpaintConfig config{.channels = ds.channels, .frames = 48, .hidden = 16};
  InpaintTrainOptions options;
  options.batch = 8;
  options.run.out = path("gan.h5");
  test::train_gan_briefly(ds, config, options, options.run.out);
  std::ifstream log(TrainingRun::log_path(options.run.out));
  std::string header;
  std::getline(log, header);
  for (const char* column : {"loss_g", "loss_d", "gp", "feat", "dis", "marg", "val_error", "val_velocity", "val_marginal", "val_blinks", "val_lips",
                             "val_loss"})
    EXPECT_NE(header.find(column), std::string::npos) << column << " in " << header;

  // The checkpoint alone rebuilds both networks.
  Generator gen(7);
  const InpaintNetworks nets = load_inpaint_networks(options.run.out, gen);
  EXPECT_FALSE(nets.gen->is_training());
  EXPECT_FALSE(nets.disc->is_training());
  EXPECT_EQ(nets.config.channels, ds.channels);
  EXPECT_EQ(nets.config.guide, InpaintGuide::none);
  EXPECT_EQ(nets.config.frames, 48);
  EXPECT_EQ(nets.config.layers, 2);
  EXPECT_EQ(nets.config.hidden, 16);
  EXPECT_DOUBLE_EQ(nets.config.dropout, 0.3);
  EXPECT_EQ(nets.config.critic_channels, config.critic_channels);
  EXPECT_EQ(nets.loss.form, AdversarialForm::hinge);
  EXPECT_DOUBLE_EQ(nets.loss.alpha_gt, 10.0);
  EXPECT_DOUBLE_EQ(nets.loss.gp, 10.0);
  EXPECT_DOUBLE_EQ(nets.loss.adversarial, 0.05);
  EXPECT_FALSE(nets.loss.alpha_on_kept);
  EXPECT_FALSE(nets.loss.feat_squared);
  // Fitted to the data: the distances (cm) are larger than the weights, so scaled down.
  EXPECT_GT(nets.config.distance_scale, 0.0);
  EXPECT_LT(nets.config.distance_scale, 1.0);

  // A missing, malformed or disagreeing key is an error naming the file (and the key).
  const Checkpoint saved = load_checkpoint(options.run.out);
  const auto error_with = [&](const char* key, const char* value) {
    Checkpoint c = saved;
    if (value) c.config[key] = value; else c.config.erase(key);
    const std::string p = path("edited.h5");
    save_checkpoint(p, c);
    return test::error_of([&] { load_inpaint_networks(p, gen); });
  };
  for (const auto& [key, value] : std::vector<std::pair<const char*, const char*>>{
           {"inpaint.channels", nullptr}, {"inpaint.hidden", "many"}, {"inpaint.guide", "sketch"},
           {"inpaint.dropout", "1.5"}, {"inpaint.critic_channels", "64,32"}, {"inpaint.loss", "lsgan"},
           {"inpaint.distance_scale", "0"}, {"inpaint.alpha_on", "both"}, {"inpaint.w_adv", "-1"},
           {"inpaint.feat_loss", "huber"}, {"inpaint.variety", "0"}}) {
    const std::string e = error_with(key, value);
    EXPECT_NE(e.find("edited.h5"), std::string::npos) << e;
    EXPECT_NE(e.find(key), std::string::npos) << e;
  }
  // A file from before the option reads as the thesis's absolute errors.
  const auto feat_squared_with = [&](const char* value) {
    Checkpoint c = saved;
    if (value) c.config["inpaint.feat_loss"] = value; else c.config.erase("inpaint.feat_loss");
    save_checkpoint(path("feat.h5"), c);
    return load_inpaint_networks(path("feat.h5"), gen).loss.feat_squared;
  };
  EXPECT_FALSE(feat_squared_with(nullptr));
  EXPECT_TRUE(feat_squared_with("squared"));
  EXPECT_EQ(nets.loss.variety, 1);
  Checkpoint older = saved;
  older.config.erase("inpaint.variety");  // before the option: one fill
  save_checkpoint(path("variety.h5"), older);
  EXPECT_EQ(load_inpaint_networks(path("variety.h5"), gen).loss.variety, 1);
  // Weights that do not fit the stored sizes.
  EXPECT_NE(error_with("inpaint.hidden", "8").find("edited.h5"), std::string::npos);
  // Sizes far past the weights (a 60 000-unit BiLSTM: ~100 GiB) are refused before the
  // networks are built, not handed to the system's allocator.
  const std::string huge = error_with("inpaint.hidden", "60000");
  EXPECT_NE(huge.find("edited.h5: config declares a GAN of 2 x BiLSTM(60000) and a critic of 64, 32, 16, 8 channels: "
                      "building it needs more than"),
            std::string::npos)
      << huge;
}

}  // namespace
}  // namespace mograd
