// Training the chapter 6 GAN end to end on the demo corpus's speech set: the run writes its
// checkpoint and a log with both losses and the penalty, and the checkpoint loads back into
// networks of the same configuration (and not into others).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "tests/support/test_support.h"
#include "train/face/simulator.h"
#include "train/models/inpaint_training.h"

namespace mograd {
namespace {

class InpaintTraining : public test::TempDirTest {};

TEST_F(InpaintTraining, WritesBothNetworksAndLogsBothLossesAndThePenalty) {
  const Dataset ds = synth::synthesize_preset("demo", 1);
  InpaintConfig config{.channels = ds.channels, .frames = 48, .hidden = 16};
  InpaintTrainOptions options;
  options.batch = 8;
  options.run.out = path("gan.h5");
  options.run.epochs = 2;
  options.run.quiet = true;
  const InpaintTrainResult r = train_inpaint(ds, config, options);
  EXPECT_EQ(r.epochs, 2);
  EXPECT_TRUE(std::isfinite(r.best_val_l1));
  std::ifstream log(TrainingRun::log_path(options.run.out));
  std::string header;
  std::getline(log, header);
  for (const char* column : {"loss_g", "loss_d", "gp", "feat", "dis", "val_loss"})
    EXPECT_NE(header.find(column), std::string::npos) << column << " in " << header;

  Generator gen(7);
  const InpaintNetworks nets = load_inpaint_networks(options.run.out, config, gen);
  EXPECT_FALSE(nets.gen->is_training());
  config.hidden = 8;
  EXPECT_NE(test::error_of([&] { load_inpaint_networks(options.run.out, config, gen); }).find("gan.h5"),
            std::string::npos);
}

}  // namespace
}  // namespace mograd
