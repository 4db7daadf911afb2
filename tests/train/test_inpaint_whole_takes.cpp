// The chapter 4 cleaner as `eval inpaint` runs it beside the GAN (train/cli/inpaint_whole_takes.h):
// at the take's own rate, its output brought to the GAN's 25 fps.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tensor/random.h"
#include "tests/support/module_support.h"
#include "tests/support/test_support.h"
#include "train/cli/inpaint_whole_takes.h"
#include "train/eval/cleaner_eval.h"
#include "train/models/inpaint_training.h"

namespace mograd {
namespace {

// A 60 fps take of 2 channels, its noisy track the clean one with a ripple.
Sequence take_at_60() {
  constexpr std::int64_t T = 120, C = 2;
  Sequence s;
  s.id = "take";
  s.fps = 60;
  std::vector<double> t(T), clean(T * C), noisy(T * C);
  for (std::int64_t i = 0; i < T; ++i) t[i] = i / 60.0;
  for (std::int64_t i = 0; i < T * C; ++i) {
    clean[i] = 0.5 + 0.4 * std::sin(0.05 * i);
    noisy[i] = clean[i] + 0.05 * std::sin(1.3 * i);
  }
  s.time = Tensor::from(std::span<const double>(t), {T}, Dtype::f64);
  s.clean = Tensor::from(std::span<const double>(clean), {T, C}, Dtype::f32);
  s.noisy = Tensor::from(std::span<const double>(noisy), {T, C}, Dtype::f32);
  return s;
}

TEST(InpaintBesideCleaner, TheCleanerRunsAtTheTakesOwnRateAndIsResampledAfter) {
  Generator gen(5);
  Cleaner cleaner(CleanerConfig{.channels = test::channel_names(2), .hidden = 8}, gen);
  test::randomize_parameters(cleaner, gen, 0.3);
  cleaner.eval();
  const Sequence native = take_at_60();
  const Tensor got = cleaned_at_inpaint_rate(cleaner, native);

  Sequence cleaned_native = native;
  cleaned_native.clean = cleaner_method(cleaner, true)(native);
  const Tensor want = at_inpaint_rate(cleaned_native).clean;
  const Tensor at_25 = cleaner_method(cleaner, true)(at_inpaint_rate(native));  // the cleaner run at 25 fps
  ASSERT_EQ(got.shape(), want.shape());
  ASSERT_EQ(got.shape(), at_25.shape());
  double differs = 0;
  for (std::int64_t i = 0; i < got.numel(); ++i) {
    EXPECT_FLOAT_EQ(got.data<float>()[i], want.data<float>()[i]) << i;
    differs = std::max(differs, std::abs(double(got.data<float>()[i]) - at_25.data<float>()[i]));
  }
  EXPECT_GT(differs, 1e-3);  // running it at 25 fps is another answer
}

}  // namespace
}  // namespace mograd
