#pragma once
// A two-epoch `train_inpaint` run for the tests that need a trained GAN file in seconds:
// `options` as given (batch, group, …) with the output, the epochs and quiet set here; the
// run must go through both epochs and validate to finite figures.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "train/models/inpaint_training.h"

namespace mograd::test {

inline void train_gan_briefly(const Dataset& ds, const InpaintConfig& config, InpaintTrainOptions options,
                              const std::string& out) {
  options.run.out = out;
  options.run.epochs = 2;
  options.run.quiet = true;
  const InpaintTrainResult r = train_inpaint(ds, config, options);
  EXPECT_EQ(r.epochs, 2);
  EXPECT_TRUE(std::isfinite(r.best_score));
  EXPECT_TRUE(std::isfinite(r.best.error));
  EXPECT_TRUE(std::isfinite(r.best.velocity_log_error));
}

}  // namespace mograd::test
