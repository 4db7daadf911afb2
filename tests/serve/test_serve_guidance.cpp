// Fills of every guidance through the HTTP API, with small untrained GANs: what must hold
// whatever the weights learned. Each fill changes the span only; the guidance reaches the
// generator (a take differing only inside the span fills differently, where under no
// guidance the erased frames cannot matter) and only from inside the span; keyframe
// guidance takes every keyframe given and keeps the keyframes' poses; a take lacking the
// track a guidance reads is refused with a message saying so.
#include <fmt/format.h>

#include "tests/serve/editor_fixture.h"
#include "tests/serve/serve_test_server.h"
#include "train/data/csv.h"

namespace mograd {
namespace {

using nlohmann::json;

constexpr std::int64_t kFrames = 64, kFirst = 20, kEnd = 40;
const char* const kGuides[] = {"none", "keyframes", "noisy", "visemes", "controls"};

// The take with its frames [from, to) changed: `clean` (and so the controls measured from
// it), or only the guidance tracks (`noisy`, `visemes`).
Sequence changed(Sequence s, std::int64_t from, std::int64_t to, bool clean) {
  s.clean = s.clean.clone();
  s.noisy = s.noisy.clone();
  const std::int64_t C = s.clean.shape()[1];
  float* x = (clean ? s.clean : s.noisy).data<float>();
  for (std::int64_t t = from; t < to; ++t)
    for (std::int64_t c = 0; c < C; ++c) x[t * C + c] = 0.5f * x[t * C + c] + 0.3f;
  if (!clean)
    for (std::int64_t t = from; t < to; ++t) s.visemes[static_cast<std::size_t>(t)] = static_cast<std::int8_t>((s.visemes[t] + 5) % 18);
  return s;
}

class ServeGuidance : public test::ServeServerTest {
 protected:
  void SetUp() override {
    test::ServeServerTest::SetUp();
    take_ = test::simulated_take(kFrames);
    // Visemes that change every 8 frames, so that any span holds several classes.
    take_.visemes.resize(kFrames);
    for (std::int64_t t = 0; t < kFrames; ++t) take_.visemes[static_cast<std::size_t>(t)] = static_cast<std::int8_t>((t / 8 * 7) % 18);
    ASSERT_TRUE(take_.noisy.defined());
    test::write_take_dataset(path("take.h5"), take_);
    test::write_editing_model(path("model.h5"), take_, {8, 16});
    serve::EditorFiles files{path("model.h5"), {}, ""};
    for (const char* g : kGuides) {
      files.gans.push_back(path(fmt::format("gan_{}.h5", g)));
      test::write_gan(files.gans.back(), parse_inpaint_guide(g));
    }
    start(files, path("take.h5"));
  }

  json fill(const std::string& guide, std::int64_t take = 0, json keyframes = {24, 33}, std::uint64_t seed = 3) {
    return ok("/api/fill", {{"take", take}, {"first", kFirst}, {"end", kEnd}, {"guide", guide}, {"seed", seed}, {"count", 2},
                            {"keyframes", std::move(keyframes)}});
  }
  // Opens `s` (written as NAME.h5) beside the take → its index.
  std::int64_t open_beside(const Sequence& s, const std::string& name) {
    test::write_take_dataset(path(name + ".h5"), s);
    return ok("/api/open", {{"path", name + ".h5"}})["take"].get<std::int64_t>();
  }

  Sequence take_;
};

TEST_F(ServeGuidance, EveryGuidanceFillsTheSpanOnly) {
  const json s = ok("/api/session", json::object());
  EXPECT_EQ(s["guides"], json::array({"none", "keyframes", "noisy", "visemes", "controls"}));
  const json before = ok("/api/take", {{"take", 0}})["current"]["weights"];
  for (const char* guide : kGuides) {
    const json f = fill(guide);
    ASSERT_EQ(f["candidates"].size(), 2u) << guide;
    EXPECT_EQ(f["candidates"][0][0].size(), static_cast<std::size_t>(kEnd - kFirst)) << guide;
    EXPECT_NE(f["candidates"][0], f["candidates"][1]) << guide << ": two seeds, one fill";
    const json kept = ok("/api/fill/apply", {{"first", kFirst}, {"end", kEnd}, {"guide", guide}, {"seed", 4}, {"keyframes", {24, 33}}});
    const json& now = kept["current"]["weights"];
    double inside = 0;
    for (std::size_t c = 0; c < 34; ++c)
      for (std::int64_t t = 0; t < kFrames; ++t) {
        if (t < kFirst || t >= kEnd) ASSERT_EQ(now[c][t], before[c][t]) << guide << ": frame " << t << " outside the span changed";
        else {
          ASSERT_EQ(now[c][t], f["candidates"][1][c][t - kFirst]) << guide << ": the kept fill is not candidate 2 (seed 4)";
          inside += std::abs(now[c][t].get<double>() - before[c][t].get<double>());
        }
      }
    EXPECT_GT(inside, 0.1) << guide << ": the fill left the span as it was";
    EXPECT_EQ(ok("/api/undo", {{"take", 0}})["current"]["weights"], before) << guide;
  }
}

TEST_F(ServeGuidance, TheGuidanceInsideTheSpanReachesTheGenerator) {
  // The same take with its animation changed inside the span only: the generator sees none
  // of those frames (they are erased), so with no guidance the fill is the same, bit for bit;
  // every other guidance reads them (keyframes their poses, controls their distances).
  const std::int64_t inside = open_beside(changed(take_, kFirst, kEnd, /*clean=*/true), "inside");
  // Only the noisy track and the visemes changed: inside the span, and outside it.
  const std::int64_t tracks = open_beside(changed(take_, kFirst, kEnd, /*clean=*/false), "tracks");
  const std::int64_t outside = open_beside(changed(changed(take_, 0, kFirst, false), kEnd, kFrames, false), "outside");
  EXPECT_EQ(fill("none", inside)["candidates"], fill("none", 0)["candidates"]);
  for (const char* guide : {"keyframes", "controls"})
    EXPECT_GT(test::distance(fill(guide, inside)["candidates"][0], fill(guide, 0)["candidates"][0]), 1e-3) << guide;
  for (const char* guide : {"noisy", "visemes"}) {
    EXPECT_GT(test::distance(fill(guide, tracks)["candidates"][0], fill(guide, 0)["candidates"][0]), 1e-3) << guide;
    // Guidance is given only where the take is erased (as in training).
    EXPECT_EQ(fill(guide, outside)["candidates"], fill(guide, 0)["candidates"]) << guide;
  }
}

TEST_F(ServeGuidance, KeyframesGuidanceTakesEveryKeyframeAndKeepsItsPose) {
  const json weights = ok("/api/take", {{"take", 0}})["current"]["weights"];
  const json one = fill("keyframes", 0, {24}), two = fill("keyframes", 0, {24, 33});
  // The second keyframe reaches the generator: the frames away from both differ too.
  double between = 0;
  for (std::size_t c = 0; c < 34; ++c)
    for (std::int64_t t = 26; t < 31; ++t)
      between += std::abs(one["candidates"][0][c][t - kFirst].get<double>() - two["candidates"][0][c][t - kFirst].get<double>());
  EXPECT_GT(between, 1e-3);
  EXPECT_EQ(fill("keyframes", 0, {33, 24, 33})["candidates"], two["candidates"]);  // order and repeats do not matter
  // Every candidate passes through every keyframe's pose, which a fill without them does not.
  const json none = fill("none");
  double none_off = 0;
  for (std::size_t k = 0; k < 2; ++k)
    for (const std::int64_t t : {24, 33})
      for (std::size_t c = 0; c < 34; ++c) {
        ASSERT_EQ(two["candidates"][k][c][t - kFirst], weights[c][t]) << "candidate " << k << " frame " << t;
        none_off += std::abs(none["candidates"][k][c][t - kFirst].get<double>() - weights[c][t].get<double>());
      }
  EXPECT_GT(none_off, 0.1);
  const json kept = ok("/api/fill/apply", {{"first", kFirst}, {"end", kEnd}, {"guide", "keyframes"}, {"seed", 3}, {"keyframes", {24, 33}}});
  for (std::size_t c = 0; c < 34; ++c) EXPECT_EQ(kept["current"]["weights"][c][33], weights[c][33]);

  const std::string span = R"("first": 20, "end": 40, "guide": "keyframes")";
  EXPECT_NE(error("/api/fill", "{" + span + "}").find("set at least one keyframe inside the span 20:40"), std::string::npos);
  EXPECT_NE(error("/api/fill", "{" + span + R"(, "keyframes": []})").find("set at least one keyframe"), std::string::npos);
  EXPECT_NE(error("/api/fill/apply", "{" + span + R"(, "keyframes": [24, 45]})").find("keyframe 45 is outside the span 20:40"),
            std::string::npos);
}

TEST_F(ServeGuidance, ATakeWithoutTheTrackAGuidanceReadsIsRefusedSayingSo) {
  export_csv(path("plain.csv"), take_, session_->layout().channels);
  const std::int64_t csv = ok("/api/open", {{"path", "plain.csv"}})["take"].get<std::int64_t>();
  const json body = {{"take", csv}, {"first", kFirst}, {"end", kEnd}, {"guide", "noisy"}};
  EXPECT_NE(error("/api/fill", body.dump()).find("noisy guidance reads the take's noisy track, and plain.csv has none"), std::string::npos);
  json v = body;
  v["guide"] = "visemes";
  EXPECT_NE(error("/api/fill/apply", v.dump()).find("visemes guidance reads the take's visemes, and plain.csv has none"),
            std::string::npos);
  // The others need nothing but the animation.
  for (const char* guide : {"none", "keyframes", "controls"}) {
    json b = body;
    b["guide"] = guide;
    b["keyframes"] = {30};
    EXPECT_EQ(ok("/api/fill", b)["candidates"].size(), 1u) << guide;
  }
  EXPECT_EQ(ok("/api/take", {{"take", csv}})["undo"], 0);
}

}  // namespace
}  // namespace mograd
