// Windows, batches, seeded shuffling, splits and resampling of sequences.
#include <gtest/gtest.h>

#include <algorithm>

#include "tests/support/test_support.h"
#include "train/data/windows.h"

namespace mograd {
namespace {

using test::error_of;

// T frames, C channels, clean[t, c] = t + 100 c, noisy = clean + 0.5, time at `fps`.
Sequence ramp(const std::string& id, std::int64_t t, std::int64_t c, double fps = 30.0) {
  Sequence s;
  s.id = id;
  s.fps = fps;
  s.time = Tensor::empty(Shape{t}, Dtype::f64);
  s.clean = Tensor::empty(Shape{t, c});
  s.noisy = Tensor::empty(Shape{t, c});
  for (std::int64_t i = 0; i < t; ++i) {
    s.time.data<double>()[i] = static_cast<double>(i) / fps;
    s.visemes.push_back(static_cast<std::int8_t>(i % 7));
    for (std::int64_t k = 0; k < c; ++k) {
      s.clean.data<float>()[i * c + k] = static_cast<float>(i + 100 * k);
      s.noisy.data<float>()[i * c + k] = static_cast<float>(i + 100 * k) + 0.5f;
    }
  }
  return s;
}

TEST(Windows, HopAndCount) {
  EXPECT_EQ(window_hop(64, 0.75), 16);
  EXPECT_EQ(window_hop(64, 0.0), 64);
  EXPECT_EQ(window_hop(4, 0.99), 1);
  EXPECT_NE(error_of([] { window_hop(64, 1.0); }).find("overlap"), std::string::npos);
  // 200 frames: starts 0, 16, …, 128 (128 + 64 = 192 ≤ 200; 144 + 64 > 200) → 9.
  std::vector<Sequence> seqs = {ramp("a", 200, 2), ramp("b", 63, 2), ramp("c", 64, 2)};
  std::vector<Window> w = make_windows(seqs, 64, 0.75);
  ASSERT_EQ(w.size(), 10u);
  EXPECT_EQ(w[0], (Window{0, 0}));
  EXPECT_EQ(w[8], (Window{0, 128}));
  EXPECT_EQ(w[9], (Window{2, 0}));
}

TEST(Windows, AShortSequenceIsOnePaddedWindowAndLongOnesAreAsBefore) {
  std::vector<Sequence> seqs = {ramp("a", 200, 2), ramp("b", 63, 2), ramp("c", 64, 2), ramp("d", 0, 2)};
  std::vector<Window> w = make_padded_windows(seqs, 64, 0.75);
  std::vector<Window> whole = make_windows(seqs, 64, 0.75);
  ASSERT_EQ(w.size(), whole.size() + 1);
  EXPECT_TRUE(std::equal(whole.begin(), whole.end(), w.begin()));  // the same windows, first
  EXPECT_EQ(w.back(), (Window{1, 0}));
  EXPECT_EQ(real_frames(seqs, w.back(), 64), 63);

  // Padded: the last real frame repeats in every track; `valid` marks the real frames.
  const Batch b = make_batch(seqs, std::vector<Window>{{0, 10}, {1, 0}}, 64);
  ASSERT_TRUE(b.valid.defined());
  EXPECT_EQ(b.valid.shape(), (Shape{2, 64, 1}));
  EXPECT_FLOAT_EQ(b.valid.at({0, 63, 0}), 1);
  EXPECT_FLOAT_EQ(b.valid.at({1, 62, 0}), 1);
  EXPECT_FLOAT_EQ(b.valid.at({1, 63, 0}), 0);
  EXPECT_FLOAT_EQ(b.clean.at({1, 63, 1}), 162);
  EXPECT_FLOAT_EQ(b.noisy.at({1, 63, 1}), 162.5);
  EXPECT_FLOAT_EQ(b.visemes.at({1, 63}), 62 % 7);
  EXPECT_NEAR(b.dt.at({1, 63, 0}), 1.0 / 30, 1e-6);
  // No padded window: no mask, the unpadded path of every loss.
  EXPECT_FALSE(make_batch(seqs, whole, 64).valid.defined());
  // Only a short sequence's window at frame 0 may run past the end.
  EXPECT_NE(error_of([&] { make_batch(seqs, std::vector<Window>{{1, 1}}, 64); }).find("outside"), std::string::npos);
  EXPECT_NE(error_of([&] { make_batch(seqs, std::vector<Window>{{0, 150}}, 64); }).find("outside"), std::string::npos);
}

TEST(Windows, BatchContents) {
  std::vector<Sequence> seqs = {ramp("a", 40, 3), ramp("b", 20, 3, 60.0)};
  seqs[0].time.data<double>()[39] = seqs[0].time.data<double>()[38] + 0.25;  // one late frame
  std::vector<Window> w = {{0, 30}, {1, 5}};
  Batch b = make_batch(seqs, w, 10);
  EXPECT_EQ(b.clean.shape(), (Shape{2, 10, 3}));
  EXPECT_EQ(b.noisy.shape(), (Shape{2, 10, 3}));
  EXPECT_EQ(b.dt.shape(), (Shape{2, 10, 1}));
  EXPECT_EQ(b.visemes.shape(), (Shape{2, 10}));
  EXPECT_FLOAT_EQ(b.clean.at({0, 0, 0}), 30);
  EXPECT_FLOAT_EQ(b.clean.at({0, 9, 2}), 239);
  EXPECT_FLOAT_EQ(b.clean.at({1, 3, 1}), 108);
  EXPECT_FLOAT_EQ(b.noisy.at({1, 3, 1}), 108.5);
  EXPECT_FLOAT_EQ(b.visemes.at({0, 0}), 30 % 7);
  EXPECT_NEAR(b.dt.at({0, 0, 0}), 1.0 / 30, 1e-6);
  EXPECT_NEAR(b.dt.at({0, 8, 0}), 0.25, 1e-6);  // t[39] − t[38]
  EXPECT_NEAR(b.dt.at({0, 9, 0}), 0.25, 1e-6);  // the last repeats
  EXPECT_NEAR(b.dt.at({1, 0, 0}), 1.0 / 60, 1e-6);
  // A sequence without noisy or visemes leaves those tracks undefined.
  seqs[1].noisy = Tensor();
  seqs[1].visemes.clear();
  Batch c = make_batch(seqs, w, 10);
  EXPECT_FALSE(c.noisy.defined());
  EXPECT_FALSE(c.visemes.defined());
  EXPECT_NE(error_of([&] { make_batch(seqs, std::vector<Window>{{1, 15}}, 10); }).find("outside"), std::string::npos);
}

TEST(Windows, FrameDeltas) {
  Sequence s = ramp("a", 4, 1);
  s.time = Tensor::from({0.0, 0.1, 0.3, 0.6}, Shape{4}, Dtype::f64);
  std::vector<double> d = frame_deltas(s).to_vector();
  ASSERT_EQ(d.size(), 4u);
  EXPECT_NEAR(d[0], 0.1, 1e-12);
  EXPECT_NEAR(d[1], 0.2, 1e-12);
  EXPECT_NEAR(d[2], 0.3, 1e-12);
  EXPECT_NEAR(d[3], 0.3, 1e-12);
}

TEST(Windows, DeltasFromFpsAlone) {
  Sequence s = ramp("a", 8, 2, 50.0);
  s.time = Tensor();
  Batch b = make_batch({s}, std::vector<Window>{{0, 2}}, 4);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(b.dt.at({0, k, 0}), 0.02, 1e-7);
  EXPECT_NEAR(frame_deltas(s).to_vector()[7], 0.02, 1e-12);
}

TEST(Windows, SeededShuffleIsDeterministic) {
  std::vector<Sequence> seqs = {ramp("a", 300, 1), ramp("b", 300, 1)};
  std::vector<Window> base = make_windows(seqs, 64, 0.75);
  std::vector<Window> x = base, y = base, z = base;
  Generator g1(7), g2(7), g3(8);
  shuffle_windows(x, g1);
  shuffle_windows(y, g2);
  shuffle_windows(z, g3);
  EXPECT_EQ(x, y);
  EXPECT_NE(x, base);
  EXPECT_NE(x, z);
  std::sort(x.begin(), x.end(), [](const Window& a, const Window& b) {
    return a.sequence != b.sequence ? a.sequence < b.sequence : a.start < b.start;
  });
  EXPECT_EQ(x, base);  // a permutation
}

TEST(Windows, BatchRanges) {
  std::vector<Window> w(10);
  EXPECT_EQ(batch_ranges(w, 4).size(), 3u);
  EXPECT_EQ(batch_ranges(w, 4).back().size(), 2u);
  EXPECT_EQ(batch_ranges(w, 4, true).size(), 2u);
}

TEST(Windows, Splits) {
  std::vector<Sequence> seqs = {ramp("a", 5, 1), ramp("b", 5, 1), ramp("c", 5, 1), ramp("d", 5, 1)};
  seqs[0].split = "train", seqs[0].subject = "s1";
  seqs[1].split = "val", seqs[1].subject = "s2";
  seqs[2].split = "train", seqs[2].subject = "s2";
  seqs[3].split = "test", seqs[3].subject = "s3";
  std::vector<Sequence> train = select_split(seqs, "train");
  ASSERT_EQ(train.size(), 2u);
  EXPECT_EQ(train[1].id, "c");
  EXPECT_EQ(select_split(seqs, "test").size(), 1u);
  EXPECT_NE(error_of([&] { select_split(seqs, "bogus"); }).find("bogus"), std::string::npos);
  EXPECT_EQ(subjects(seqs), (std::vector<std::string>{"s1", "s2", "s3"}));
  SubjectSplit l = leave_one_subject_out(seqs, "s2");
  ASSERT_EQ(l.test.size(), 2u);
  EXPECT_EQ(l.test[0].id, "b");
  ASSERT_EQ(l.train.size(), 2u);
  EXPECT_EQ(l.train[1].id, "d");
  EXPECT_NE(error_of([&] { leave_one_subject_out(seqs, "s9"); }).find("s9"), std::string::npos);
}

TEST(Windows, ResampleLinear) {
  // Non-uniform time stamps, values linear in time: the resampled values stay on the line.
  Sequence s;
  s.id = "r";
  s.time = Tensor::from({0.0, 0.05, 0.2, 0.25, 0.5}, Shape{5}, Dtype::f64);
  s.clean = Tensor::empty(Shape{5, 2});
  s.noisy = Tensor::empty(Shape{5, 2});
  std::vector<double> t = s.time.to_vector();
  for (int i = 0; i < 5; ++i) {
    s.clean.data<float>()[2 * i] = static_cast<float>(10 * t[i]);
    s.clean.data<float>()[2 * i + 1] = static_cast<float>(1 - 2 * t[i]);
    s.noisy.data<float>()[2 * i] = static_cast<float>(-t[i]);
    s.noisy.data<float>()[2 * i + 1] = 0;
  }
  s.visemes = {1, 2, 3, 4, 5};
  Sequence r = resample(s, 10.0);
  ASSERT_EQ(r.frames(), 6);  // 0, 0.1, …, 0.5
  EXPECT_DOUBLE_EQ(r.fps, 10.0);
  for (int k = 0; k < 6; ++k) {
    double tk = k / 10.0;
    EXPECT_NEAR(r.time.at({k}), tk, 1e-12);
    EXPECT_NEAR(r.clean.at({k, 0}), 10 * tk, 1e-5);
    EXPECT_NEAR(r.clean.at({k, 1}), 1 - 2 * tk, 1e-5);
    EXPECT_NEAR(r.noisy.at({k, 0}), -tk, 1e-6);
  }
  // Nearest frame: 0.1 → 0.05 (frame 1), 0.2 → frame 2, 0.3 → 0.25 (frame 3), 0.4 → 0.5 (frame 4).
  EXPECT_EQ(r.visemes, (std::vector<std::int8_t>{1, 2, 3, 4, 5, 5}));
}

TEST(Windows, ResampleUpAndDown) {
  Sequence s = ramp("a", 31, 1, 30.0);  // 1 s at 30 fps, clean = frame index
  Sequence up = resample(s, 60.0);
  ASSERT_EQ(up.frames(), 61);
  EXPECT_NEAR(up.clean.at({1, 0}), 0.5, 1e-5);
  EXPECT_NEAR(up.clean.at({60, 0}), 30, 1e-4);
  Sequence down = resample(s, 10.0);
  ASSERT_EQ(down.frames(), 11);
  EXPECT_NEAR(down.clean.at({4, 0}), 12, 1e-4);
  EXPECT_EQ(down.visemes[4], 12 % 7);
  EXPECT_NE(error_of([&] { resample(s, 0); }).find("fps"), std::string::npos);
}

}  // namespace
}  // namespace mograd
