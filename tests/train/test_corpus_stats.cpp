// Corpus statistics on a hand-made dataset whose answers are known.
#include <gtest/gtest.h>

#include "train/eval/corpus_stats.h"

namespace mograd {
namespace {

// One minute at 10 fps: eyeBlinkLeft blinks 3 times (peak 1.0), the noisy track only
// reaches 0.6 and is offset by 0.1 everywhere else, an error no smoothing can remove.
Dataset three_blinks() {
  const std::int64_t T = 600;
  Dataset ds;
  ds.channels = {"eyeBlinkLeft", "jawOpen"};
  Sequence s;
  s.id = "s";
  s.split = "train";
  s.fps = 10;
  std::vector<double> time(T), clean(T * 2, 0.0), noisy(T * 2, 0.1);
  for (std::int64_t t = 0; t < T; ++t) time[t] = static_cast<double>(t) / 10.0;
  for (std::int64_t start : {100, 300, 500})
    for (std::int64_t k = 0; k < 3; ++k) {
      clean[(start + k) * 2] = k == 1 ? 1.0 : 0.6;
      noisy[(start + k) * 2] = k == 1 ? 0.6 : 0.4;
    }
  s.time = Tensor::from(time, {T}, Dtype::f64);
  s.clean = Tensor::from(clean, {T, 2});
  s.noisy = Tensor::from(noisy, {T, 2});
  ds.sequences.push_back(s);
  return ds;
}

TEST(CorpusStats, CountsBlinksAndTheirDepth) {
  CorpusStats st = corpus_stats(three_blinks());
  EXPECT_NEAR(st.minutes, 59.9 / 60.0, 1e-9);
  EXPECT_NEAR(st.blinks_per_minute, 3.0 / st.minutes, 1e-9);
  EXPECT_NEAR(st.blink_depth_clean, 1.0, 1e-6);
  EXPECT_NEAR(st.blink_depth_noisy, 0.6, 1e-6);
  EXPECT_NEAR(st.channel_max[0], 1.0, 1e-6);
}

TEST(CorpusStats, SmoothingCannotRemoveAnOffset) {
  CorpusStats st = corpus_stats(three_blinks());
  ASSERT_EQ(st.smoothing.size(), 6u);
  EXPECT_GT(st.noisy_mse, 0.0);
  // The offset dominates the error; smoothing only spreads the blink differences.
  EXPECT_GT(st.best.mse, 0.75 * st.noisy_mse);
}

}  // namespace
}  // namespace mograd
