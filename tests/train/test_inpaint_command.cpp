// mograd inpaint's pieces: the --mask ranges and their errors, and a generator applied to a
// whole take longer than its training window, whose kept frames stay the input's bits and
// whose samples differ only inside the gaps; guidance files read into the generator's
// columns, and a file of another kind than the model's is an error.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "tensor/error.h"
#include "tensor/random.h"
#include "tests/support/test_support.h"
#include "train/cli/inpaint_command.h"
#include "train/cli/inpaint_guidance.h"
#include "train/io/text_file.h"
#include "train/models/inpaint_apply.h"

namespace mograd {
namespace {

void expect_mask_error(const std::string& mask, const std::string& says) {
  try {
    parse_frame_ranges(mask, 100);
    ADD_FAILURE() << "--mask " << mask << " was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(mask), std::string::npos) << e.what();
  }
}

TEST(InpaintMask, ParsesHalfOpenRangesSorted) {
  const std::vector<FrameGap> r = parse_frame_ranges("60:100,0:1,10:20", 100);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].begin, 0);
  EXPECT_EQ(r[0].end, 1);
  EXPECT_EQ(r[1].begin, 10);
  EXPECT_EQ(r[2].end, 100);
  const std::vector<float> m = gap_mask(r, 100);
  EXPECT_EQ(m[0], 1.0f);
  EXPECT_EQ(m[9], 0.0f);
  EXPECT_EQ(m[10], 1.0f);
  EXPECT_EQ(m[20], 0.0f);  // b itself is kept
  EXPECT_EQ(m[99], 1.0f);
}

TEST(InpaintMask, RejectsBadRangesClearly) {
  expect_mask_error("20:10", "range 1 (20:10) is empty");
  expect_mask_error("5:5", "is empty");
  expect_mask_error("90:101", "outside the take's frames 0:100");
  expect_mask_error("-1:5", "outside the take's frames");
  expect_mask_error("10:30,20:40", "ranges 10:30 and 20:40 overlap");
  expect_mask_error("10-20", "expected a:b");
  expect_mask_error("10:x", "where a frame index (an integer) was expected");
  expect_mask_error("10:20,", "expected another range");
  expect_mask_error("", "expected a:b");
}

TEST(InpaintCommand, NumbersSamplesBeforeTheExtension) {
  EXPECT_EQ(inpaint_sample_path("out/take.csv", 1, 1), "out/take.csv");
  EXPECT_EQ(inpaint_sample_path("out/take.csv", 2, 3), "out/take_2.csv");
  EXPECT_EQ(inpaint_sample_path("take.h5", 3, 3), "take_3.h5");
}

class InpaintTake : public ::testing::Test {
 protected:
  // A window of 16 frames in training; the take below is 50.
  InpaintConfig config{.channels = {"jawOpen", "mouthClose", "eyeBlinkLeft"}, .frames = 16, .hidden = 8};
  Generator init{3};
  InpaintGenerator generator{config, init};
  Tensor take;
  std::vector<FrameGap> gaps{{10, 20}, {30, 35}};

  void SetUp() override {
    generator.eval();
    Generator data(11);
    take = rand_uniform({50, 3}, 0.0, 1.0, data);
  }
};

TEST_F(InpaintTake, KeepsTheUnmaskedFramesBitForBitAndSamplesDifferOnlyInTheGaps) {
  const Tensor a = inpaint_take(generator, take, gaps, Tensor(), 1);
  const Tensor b = inpaint_take(generator, take, gaps, Tensor(), 2);
  ASSERT_EQ(a.shape(), take.shape());
  const std::vector<float> m = gap_mask(gaps, 50);
  const float* x = take.data<float>();
  const float* pa = a.data<float>();
  const float* pb = b.data<float>();
  std::int64_t differing = 0;
  for (std::int64_t t = 0; t < 50; ++t) {
    if (m[t] == 0.0f) {
      EXPECT_EQ(std::memcmp(pa + t * 3, x + t * 3, 3 * sizeof(float)), 0) << "kept frame " << t << " changed";
      EXPECT_EQ(std::memcmp(pb + t * 3, x + t * 3, 3 * sizeof(float)), 0) << "kept frame " << t << " changed";
      continue;
    }
    for (std::int64_t n = 0; n < 3; ++n) differing += pa[t * 3 + n] != pb[t * 3 + n];
  }
  EXPECT_EQ(differing, 15 * 3) << "two seeds should fill every erased value differently";
  // The same seed draws the same filling.
  const Tensor again = inpaint_take(generator, take, gaps, Tensor(), 1);
  EXPECT_EQ(std::memcmp(again.data<float>(), pa, 150 * sizeof(float)), 0);
}

TEST(InpaintGuidance, KeyframesAndVisemesBecomeTheGeneratorsColumns) {
  const Tensor values = Tensor::from({0.1, 0.2, 0.3, 0.4}, {2, 2});
  const Tensor k = keyframe_guidance({1, 3}, values, 5);
  ASSERT_EQ(k.shape(), Shape({5, 3}));
  EXPECT_FLOAT_EQ(k.data<float>()[1 * 3 + 0], 0.1f);
  EXPECT_FLOAT_EQ(k.data<float>()[3 * 3 + 1], 0.4f);
  EXPECT_EQ(k.data<float>()[3 * 3 + 2], 1.0f);
  EXPECT_EQ(k.data<float>()[2 * 3 + 2], 0.0f);
  EXPECT_THROW(keyframe_guidance({5}, values, 5), Error);
  const Tensor v = viseme_guidance({0, 15, 17});
  ASSERT_EQ(v.shape(), Shape({3, 18}));
  EXPECT_EQ(v.data<float>()[1 * 18 + 15], 1.0f);
  EXPECT_THROW(viseme_guidance({18}), Error);
}

class InpaintGuidanceFile : public test::TempDirTest {
 protected:
  Sequence take;
  void SetUp() override {
    test::TempDirTest::SetUp();
    take.clean = Tensor::zeros({6, 2});
    take.time = Tensor::from({0.0, 0.04, 0.08, 0.12, 0.16, 0.2}, {6}, Dtype::f64);
  }
};

TEST_F(InpaintGuidanceFile, VisemeRowsHoldUntilTheNextAndTakeNamesOrIndices) {
  write_text_atomically(path("v.csv"), "frame,viseme\n2,m+b+p\n4,17\n");
  const Tensor v = read_inpaint_guidance(InpaintGuide::visemes, {.visemes = path("v.csv")}, take, {"a", "b"}, "m.h5");
  ASSERT_EQ(v.shape(), Shape({6, 18}));
  const int want[] = {0, 0, 15, 15, 17, 17};  // silence before the first row
  for (int t = 0; t < 6; ++t) EXPECT_EQ(v.data<float>()[t * 18 + want[t]], 1.0f) << "frame " << t;
}

TEST_F(InpaintGuidanceFile, AFileOfAnotherKindThanTheModelsIsAnError) {
  write_text_atomically(path("v.csv"), "frame,viseme\n0,sil\n");
  try {
    read_inpaint_guidance(InpaintGuide::noisy, {.visemes = path("v.csv")}, take, {"a", "b"}, "m.h5");
    ADD_FAILURE() << "visemes given to a noisy model";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("m.h5 was trained with noisy guidance, so it reads --noisy"), std::string::npos)
        << e.what();
  }
  write_text_atomically(path("bad.csv"), "frame,viseme\n3,sil\n2,sil\n");
  EXPECT_THROW(read_inpaint_guidance(InpaintGuide::visemes, {.visemes = path("bad.csv")}, take, {"a", "b"}, "m.h5"),
               Error);
  EXPECT_THROW(read_inpaint_guidance(InpaintGuide::keyframes, {}, take, {"a", "b"}, "m.h5"), Error);
}

}  // namespace
}  // namespace mograd
