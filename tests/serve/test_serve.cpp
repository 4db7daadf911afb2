// `mograd serve` through its HTTP API, as the page uses it: the page and the session, an
// edit that rebuilds the blendshape curves, previews, undo / redo / reset, fills and cleans,
// saves (plain, Live Link Face with every input column, HDF5), a second take; and what it
// refuses: foreign Host and Origin headers, files outside its root, malformed and oversized
// bodies (each a 4xx with a message, the server serving on), and concurrent edits.
#include <atomic>
#include <fcntl.h>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

#include "tensor/ops_shape.h"
#include "tests/serve/editor_fixture.h"
#include "tests/serve/serve_test_server.h"
#include "train/data/csv.h"
#include "train/models/take_edit.h"

namespace mograd {
namespace {

using nlohmann::json;

constexpr std::int64_t kFrames = 64;

class Serve : public test::ServeServerTest {
 protected:
  void SetUp() override {
    test::ServeServerTest::SetUp();
    take_ = test::simulated_take(kFrames);
    test::write_take_dataset(path("take.h5"), take_);
    test::write_editing_model(path("model.h5"), take_, {8, 16});
    test::write_gan(path("gan.h5"));
    test::write_cleaner(path("cleaner.h5"));
    start({path("model.h5"), {path("gan.h5")}, path("cleaner.h5")}, path("take.h5"));
  }

  Sequence take_;
};

using test::distance;

json raised_curve(const json& take, const std::string& control, double by) {
  std::vector<double> v = take["current"]["controls"][control].get<std::vector<double>>();
  for (std::size_t t = 20; t < 40; ++t) v[t] += by;
  return {{"curves", {{control, v}}}};
}

TEST_F(Serve, ServesThePageAndTheSession) {
  auto page = client_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<title>mograd editor</title>"), std::string::npos);
  EXPECT_NE(page->get_header_value("Content-Security-Policy").find("default-src 'self'"), std::string::npos);
  auto js = client_->Get("/editor.js");
  ASSERT_TRUE(js);
  EXPECT_NE(js->body.find("/api/edit"), std::string::npos);
  EXPECT_EQ(client_->Get("/nothing")->status, 404);

  const json s = ok("/api/session", json::object());
  ASSERT_EQ(s["controls"].size(), 12u);  // 6 lower face, 2 eyelids, 4 brows
  EXPECT_EQ(s["controls"][0]["name"], "inner_lip_vertical");
  EXPECT_EQ(s["channels"].size(), 34u);
  EXPECT_EQ(s["face"]["landmarks"].size(), 22u);
  EXPECT_EQ(s["face"]["correctives"].size(), 11u);  // drawn with the face: w_a · w_b Δ^corr
  EXPECT_EQ(s["guides"], json::array({"none"}));
  EXPECT_TRUE(s["cleaner"].get<bool>());
  const json t = ok("/api/take", {{"take", 0}});
  EXPECT_EQ(t["frames"], kFrames);
  EXPECT_EQ(t["current"]["weights"].size(), 34u);
  EXPECT_EQ(t["current"]["weights"][0].size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(t["undo"], 0);
}

TEST_F(Serve, AnEditRebuildsTheCurvesAndUndoRedoWalkTheHistory) {
  const json before = ok("/api/take", {{"take", 0}});
  json preview = raised_curve(before, "inner_lip_vertical", 0.8);
  preview["preview"] = true;
  const json p = ok("/api/edit", preview);
  EXPECT_EQ(p["undo"], 0);  // a preview is no undo step
  EXPECT_GT(distance(p["current"]["weights"], before["current"]["weights"]), 1e-3);
  EXPECT_EQ(ok("/api/take", {{"take", 0}})["current"]["weights"], before["current"]["weights"]);

  const json e = ok("/api/edit", raised_curve(before, "inner_lip_vertical", 0.8));
  EXPECT_EQ(e["undo"], 1);
  EXPECT_EQ(e["current"]["weights"], p["current"]["weights"]);
  EXPECT_NEAR(e["current"]["controls"]["inner_lip_vertical"][30].get<double>(),
              before["current"]["controls"]["inner_lip_vertical"][30].get<double>() + 0.8, 1e-5);
  EXPECT_GE(e["model_ms"].get<double>(), 0.0);

  const json u = ok("/api/undo", {{"take", 0}});
  EXPECT_TRUE(u["changed"].get<bool>());
  EXPECT_EQ(u["current"]["weights"], before["current"]["weights"]);
  EXPECT_EQ(u["redo"], 1);
  EXPECT_FALSE(ok("/api/undo", {{"take", 0}})["changed"].get<bool>());
  const json r = ok("/api/redo", {{"take", 0}});
  EXPECT_EQ(r["current"]["weights"], e["current"]["weights"]);
  const json reset = ok("/api/reset", {{"take", 0}});
  EXPECT_EQ(reset["current"]["weights"], before["current"]["weights"]);
  EXPECT_EQ(reset["undo"], 2);  // reset is an undo step too
}

// An edit as `mograd edit` makes it: the frames it changed (20-39) meet their controls, measured
// back on the rig, and only they and their blend (8 frames either side) move.
TEST_F(Serve, AnEditChangesItsFramesOnlyAndMeetsItsControls) {
  const json before = ok("/api/take", {{"take", 0}});
  const double by = 0.3;
  const json e = ok("/api/edit", raised_curve(before, "inner_lip_vertical", by));
  const json& now = e["current"]["weights"];
  const std::int64_t C = static_cast<std::int64_t>(now.size());
  Tensor weights = Tensor::empty({kFrames, C});
  for (std::int64_t c = 0; c < C; ++c)
    for (std::int64_t t = 0; t < kFrames; ++t) {
      weights.data<float>()[t * C + c] = now[c][t].get<float>();
      if (t < 20 - kEditBlendFrames || t >= 40 + kEditBlendFrames) {
        ASSERT_EQ(now[c][t], before["current"]["weights"][c][t]) << "frame " << t << " outside the edit and its blend moved";
      }
    }
  const EditingLayout& layout = session_->layout();
  const Tensor measured = layout.measure(weights);
  const std::int64_t D = measured.shape()[1], d = layout.distance_index("inner_lip_vertical");
  for (std::int64_t t = 20; t < 40; ++t) {
    const double target = before["current"]["controls"]["inner_lip_vertical"][t].get<double>() + by;
    EXPECT_NEAR(measured.data<float>()[t * D + d], target, 0.1 * by) << "frame " << t;
  }
}

TEST_F(Serve, FillsASpanWithCandidatesAndKeepsTheChosenOne) {
  const json before = ok("/api/take", {{"take", 0}});
  const json f = ok("/api/fill", {{"first", 10}, {"end", 30}, {"guide", "none"}, {"seed", 4}, {"count", 3}});
  ASSERT_EQ(f["candidates"].size(), 3u);
  EXPECT_EQ(f["candidates"][0].size(), 34u);
  EXPECT_EQ(f["candidates"][0][0].size(), 20u);
  EXPECT_NE(f["candidates"][0], f["candidates"][1]);  // different noise, different fills
  const json kept = ok("/api/fill/apply", {{"first", 10}, {"end", 30}, {"guide", "none"}, {"seed", 5}});
  EXPECT_EQ(kept["undo"], 1);
  for (std::size_t c = 0; c < 34; ++c) {
    for (std::int64_t t = 0; t < kFrames; ++t) {
      const double now = kept["current"]["weights"][c][t], was = before["current"]["weights"][c][t];
      if (t < 10 || t >= 30) ASSERT_EQ(now, was) << "frame " << t << " outside the span changed";
      else ASSERT_EQ(now, f["candidates"][1][c][t - 10].get<double>());  // seed 5 = candidate 2
    }
  }
  // Only a GAN of no guidance is loaded: every other guidance is refused, naming what is.
  for (const char* guide : {"keyframes", "noisy", "visemes", "controls"}) {
    const json body = {{"first", 1}, {"end", 5}, {"guide", guide}, {"keyframes", {2}}};
    for (const char* endpoint : {"/api/fill", "/api/fill/apply"})
      EXPECT_NE(error(endpoint, body.dump()).find(fmt::format("no inpainting GAN with '{}' guidance is loaded (loaded: none", guide)),
                std::string::npos)
          << endpoint << " " << guide;
  }
  EXPECT_EQ(ok("/api/take", {{"take", 0}})["undo"], 1);  // the refused fills changed nothing
}

TEST_F(Serve, ReloadReadsTheFileAgainAsOneUndoStep) {
  const json before = ok("/api/take", {{"take", 0}});
  const json e = ok("/api/edit", raised_curve(before, "inner_lip_vertical", 0.8));
  // Unchanged on disk: the take as read comes back, and undo brings the edit back.
  const json r = ok("/api/reload", {{"take", 0}});
  EXPECT_EQ(r["undo"], 2);
  EXPECT_EQ(r["current"]["weights"], before["current"]["weights"]);
  EXPECT_EQ(ok("/api/undo", {{"take", 0}})["current"]["weights"], e["current"]["weights"]);
  // Changed on disk (another take of the same length): it becomes the original too.
  const Sequence other = test::simulated_take(kFrames, 99);
  test::write_take_dataset(path("take.h5"), other);
  const json changed = ok("/api/reload", {{"take", 0}});
  EXPECT_EQ(changed["redo"], 0);
  EXPECT_EQ(changed["original"], changed["current"]);
  EXPECT_NEAR(changed["current"]["weights"][0][7].get<double>(), other.clean.data<float>()[7 * 34], 1e-6);
  EXPECT_GT(distance(changed["current"]["weights"], before["current"]["weights"]), 1e-2);
  EXPECT_EQ(ok("/api/reset", {{"take", 0}})["current"]["weights"], changed["current"]["weights"]);  // Reset: the file as reloaded
  EXPECT_EQ(ok("/api/undo", {{"take", 0}})["current"]["weights"], changed["current"]["weights"]);
  EXPECT_EQ(ok("/api/undo", {{"take", 0}})["current"]["weights"], e["current"]["weights"]);  // nothing is lost
  // A file of another length would not fit the history: refused, the take as it was.
  test::write_take_dataset(path("take.h5"), test::simulated_take(kFrames + 5, 99));
  EXPECT_NE(error("/api/reload", R"({"take": 0})").find("now has 69 frames, the take open has 64"), std::string::npos);
  std::filesystem::remove(path("take.h5"));
  EXPECT_NE(error("/api/reload", R"({"take": 0})").find("take.h5"), std::string::npos);
  EXPECT_EQ(ok("/api/take", {{"take", 0}})["current"]["weights"], e["current"]["weights"]);
  // A take the page opened is read again from under the root.
  export_csv(path("second.csv"), take_, session_->layout().channels);
  ok("/api/open", {{"path", "second.csv"}});
  const json r1 = ok("/api/reload", {{"take", 1}});
  EXPECT_EQ(r1["name"], "second.csv");
  EXPECT_EQ(r1["undo"], 1);
  EXPECT_NE(error("/api/reload", R"({"take": 2})").find("'take' = 2 must be in [0, 1]"), std::string::npos);
}

TEST_F(Serve, CleansASpanOnly) {
  const json before = ok("/api/take", {{"take", 0}});
  const json c = ok("/api/clean", {{"first", 20}, {"end", 40}});
  EXPECT_EQ(c["undo"], 1);
  EXPECT_EQ(c["current"]["weights"][0][5], before["current"]["weights"][0][5]);
  EXPECT_EQ(c["current"]["weights"][0][50], before["current"]["weights"][0][50]);
  EXPECT_GT(c["current"]["weights"][0][30].get<double>(), before["current"]["weights"][0][30].get<double>() + 0.01);
}

TEST_F(Serve, SavesEveryFormatAtomicallyUnderItsRoot) {
  const json e = ok("/api/edit", raised_curve(ok("/api/take", {{"take", 0}}), "eyelid_left", -0.3));
  EXPECT_NE(ok("/api/save", {{"path", "out.csv"}, {"format", "csv"}})["saved"].get<std::string>().find("out.csv"), std::string::npos);
  const CsvImportResult back = import_csv(path("out.csv"), session_->layout().channels);
  ASSERT_EQ(back.sequence.frames(), kFrames);
  for (std::int64_t t = 0; t < kFrames; ++t)
    ASSERT_NEAR(back.sequence.clean.data<float>()[t * 34 + 3], e["current"]["weights"][3][t].get<double>(), 5e-7);
  ok("/api/save", {{"path", "out.h5"}, {"format", "h5"}});
  const Dataset ds = read_dataset(path("out.h5"));
  ASSERT_EQ(ds.sequences.size(), 1u);
  EXPECT_NEAR(ds.sequences[0].clean.data<float>()[10 * 34], e["current"]["weights"][0][10].get<double>(), 5e-7);
  ASSERT_TRUE(ds.rig.has_value());
  std::filesystem::create_directories(dir_ / "sub");
  ok("/api/save", {{"path", "sub/out_llf.csv"}, {"format", "llf"}});
  std::string header;
  std::getline(std::ifstream(path("sub/out_llf.csv")), header);
  EXPECT_EQ(header.rfind("Timecode,BlendshapeCount,EyeBlinkLeft", 0), 0u) << header;
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path() << " left behind";

  EXPECT_NE(error("/api/save", R"({"path": "../escape.csv"})").find("climbs out of the served directory"), std::string::npos);
  EXPECT_NE(error("/api/save", R"({"path": "/tmp/escape.csv"})").find("is an absolute path"), std::string::npos);
  std::filesystem::create_directory_symlink("/tmp", dir_ / "link");
  EXPECT_NE(error("/api/save", R"({"path": "link/escape.csv"})").find("leads out of the served directory"), std::string::npos);
  EXPECT_NE(error("/api/save", R"({"path": "out.txt", "format": "csv"})").find("needs a .csv name"), std::string::npos);
  EXPECT_NE(error("/api/save", R"({"path": "out.csv", "format": "xls"})").find("'format' must be csv, llf or h5"), std::string::npos);
  EXPECT_NE(error("/api/save", R"({"path": "missing/out.csv"})").find("missing"), std::string::npos);
  EXPECT_NE(error("/api/open", R"({"path": "../take.h5"})").find("climbs out"), std::string::npos);
}

// Opening a FIFO blocks until another process opens its other end: a save to one would hold
// the session, and every request after it would wait. FIFOs and directories are refused at
// once, each a 400 with a message, and the server serves on.
TEST_F(Serve, AFifoOrDirectoryIsRefusedAtOnceAndTheServerServesOn) {
  client_->set_read_timeout(5, 0);  // a blocked request is no answer in 5 s, not a hung test
  // The error of `body` at `endpoint`, which names `fifo`. A request that opened the FIFO
  // would be blocked there still: its other end, opened and closed, lets it return, so that
  // the next request (and the server's stop) is not stuck behind it.
  const auto refused = [&](const std::string& endpoint, const std::string& body, const std::string& fifo) {
    const std::string e = error(endpoint, body);
    const int fd = ::open(path(fifo).c_str(), O_RDWR | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    return e;
  };
  for (const char* fifo : {"save.csv", "open.csv"}) ASSERT_EQ(::mkfifo(path(fifo).c_str(), 0600), 0);
  EXPECT_NE(refused("/api/save", R"({"path": "save.csv", "format": "csv"})", "save.csv").find("'save.csv' is a FIFO (named pipe)"),
            std::string::npos);
  EXPECT_NE(refused("/api/open", R"({"path": "open.csv"})", "open.csv").find("'open.csv' is a FIFO (named pipe)"), std::string::npos);
  std::filesystem::create_directory(dir_ / "dir.csv");
  EXPECT_NE(error("/api/save", R"({"path": "dir.csv", "format": "csv"})").find("'dir.csv' is a directory"), std::string::npos);
  EXPECT_NE(error("/api/open", R"({"path": "dir.csv"})").find("'dir.csv' is a directory"), std::string::npos);
  // A take the page opened whose file has become a FIFO since is not read again.
  export_csv(path("second.csv"), take_, session_->layout().channels);
  ok("/api/open", {{"path", "second.csv"}});
  std::filesystem::remove(path("second.csv"));
  ASSERT_EQ(::mkfifo(path("second.csv").c_str(), 0600), 0);
  EXPECT_NE(refused("/api/reload", R"({"take": 1})", "second.csv").find("'second.csv' is a FIFO (named pipe)"), std::string::npos);
  EXPECT_EQ(ok("/api/take", {{"take", 0}})["frames"], kFrames);
}

TEST_F(Serve, ALiveLinkFaceTakeKeepsEveryColumnItHad) {
  // A Live Link Face CSV with head rotations the model does not animate: saved back in
  // that layout, the rotations are the input's, the blendshapes the edit's.
  CsvExportOptions opts;
  opts.layout = CsvLayout::live_link_face;
  Sequence with_head = take_;
  const std::vector<std::string> channels = session_->layout().channels;
  std::vector<std::string> all = channels;
  all.push_back("HeadYaw");
  Tensor yaw = Tensor::full({kFrames, 1}, 0.25f);
  with_head.clean = concat({take_.clean, yaw}, 1);
  export_csv(path("llf.csv"), with_head, all, opts);
  const json t = ok("/api/open", {{"path", "llf.csv"}});
  EXPECT_EQ(t["take"], 1);
  EXPECT_EQ(t["frames"], kFrames);
  json edit = raised_curve(t, "inner_lip_vertical", 0.5);
  edit["take"] = 1;
  ok("/api/edit", edit);
  ok("/api/save", {{"take", 1}, {"path", "llf_out.csv"}, {"format", "llf"}});
  const CsvImportResult back = import_csv(path("llf_out.csv"), {"HeadYaw", "JawOpen"});
  EXPECT_EQ(back.layout, CsvLayout::live_link_face);
  EXPECT_FLOAT_EQ(back.sequence.clean.data<float>()[2 * 2], 0.25f);
  EXPECT_NE(error("/api/take", R"({"take": 2})").find("'take' = 2 must be in [0, 1]"), std::string::npos);
}

TEST_F(Serve, RefusesRequestsFromOtherHostsAndSites) {
  const std::string port = std::to_string(port_);
  auto [s1, j1] = post("/api/session", "{}", {{"Host", "evil.example:" + port}});
  EXPECT_EQ(s1, 403);
  EXPECT_NE(j1["error"].get<std::string>().find("answers only to its own address"), std::string::npos);
  auto [s2, j2] = post("/api/session", "{}", {{"Origin", "http://evil.example"}});
  EXPECT_EQ(s2, 403);
  EXPECT_NE(j2["error"].get<std::string>().find("requests from other sites are refused"), std::string::npos);
  EXPECT_EQ(post("/api/session", "{}", {{"Origin", "http://localhost:" + port}}).first, 200);
  EXPECT_EQ(post("/api/session", "{}", {{"Host", "localhost:" + port}}).first, 200);
  // A form post from another page cannot send JSON without the browser asking first.
  auto form = client_->Post("/api/reset", "take=0", "application/x-www-form-urlencoded");
  ASSERT_TRUE(form);
  EXPECT_EQ(form->status, 403);
  EXPECT_EQ(client_->Get("/", {{"Host", "127.0.0.1.evil.example:" + port}})->status, 403);
}

TEST_F(Serve, MalformedRequestsGetAClearMessageAndTheServerServesOn) {
  const std::pair<const char*, const char*> cases[] = {
      {"{", "not valid JSON"},
      {"[1, 2]", "must be a JSON object"},
      {R"({"curves": {}})", "needs 'curves'"},
      {R"({"curves": {"nose": [1]}})", "'nose' is not a control curve"},
      {R"({"curves": {"eyelid_left": "high"}})", "must be a non-empty array"},
      {R"({"curves": {"eyelid_left": [1, "x"]}})", "value 1 must be a number"},
      {R"({"curves": {"eyelid_left": [1e300]}})", "within ±100 cm"},
      {R"({"first": 63, "curves": {"eyelid_left": [1, 1]}})", "run past the take's 64 frames"},
      {R"({"first": -1, "curves": {"eyelid_left": [1]}})", "'first' = -1 must be in [0, 63]"},
      {R"({"first": 18446744073709551615, "curves": {"eyelid_left": [1]}})", "'first' = 18446744073709551615 must be in [0, 63]"},
      {R"({"take": 1.5, "curves": {"eyelid_left": [1]}})", "'take' must be an integer"},
      {R"({"preview": 1, "curves": {"eyelid_left": [1]}})", "'preview' must be true or false"},
  };
  for (const auto& [body, says] : cases)
    EXPECT_NE(error("/api/edit", body).find(says), std::string::npos) << body;
  EXPECT_NE(error("/api/fill", R"({"first": 10, "end": 10})").find("is empty"), std::string::npos);
  EXPECT_NE(error("/api/fill", R"({"first": 1, "end": 9, "count": 99})").find("'count' = 99 must be in [1, 8]"), std::string::npos);
  EXPECT_NE(error("/api/fill", R"({"first": 1, "end": 9, "seed": -3})").find("'seed' must be a non-negative integer"), std::string::npos);
  EXPECT_NE(error("/api/fill", R"({"first": 1, "end": 9, "keyframes": [64]})").find("every keyframe must be a frame in [0, 64)"),
            std::string::npos);
  const std::string huge(serve::kMaxRequestBytes + 10, ' ');
  EXPECT_NE(error("/api/edit", huge, 413).find("too large"), std::string::npos);
  EXPECT_NE(error("/api/nothing", "{}", 404).find("no such page or endpoint"), std::string::npos);
  EXPECT_EQ(ok("/api/take", {{"take", 0}})["undo"], 0);  // nothing above changed the take
}

TEST_F(Serve, ConcurrentEditsAreEachOneUndoStep) {
  const json before = ok("/api/take", {{"take", 0}});
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&, k] {
      httplib::Client c("127.0.0.1", port_);
      for (int i = 0; i < 6; ++i) {
        const json body = raised_curve(before, k % 2 ? "eyelid_left" : "inner_lip_vertical", 0.01 * (i + 1));
        auto res = c.Post("/api/edit", body.dump(), "application/json");
        if (!res || res->status != 200) ++failures;
      }
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(ok("/api/take", {{"take", 0}})["undo"], 24);
}

TEST_F(Serve, ATakeThatDoesNotFitTheModelIsRefusedOrNoted) {
  Dataset ds;
  ds.channels = {"jawOpen", "eyeBlinkLeft"};
  Sequence s = take_;
  s.clean = index_select(take_.clean, 1, {0, 23});
  s.noisy = Tensor();
  ds.sequences.push_back(s);
  write_dataset(path("two.h5"), ds);
  EXPECT_NE(error("/api/open", R"({"path": "two.h5"})").find("two.h5: no channel 'mouthClose', which the editing model animates"),
            std::string::npos);
  Sequence partial = take_;
  partial.clean = index_select(take_.clean, 1, {0, 1});
  export_csv(path("two.csv"), partial, {"jawOpen", "mouthClose"});
  const json t = ok("/api/open", {{"path", "two.csv"}});
  EXPECT_EQ(t["missing_channels"].size(), 32u);
  EXPECT_NE(error("/api/open", R"({"path": "absent.csv"})").find("absent.csv"), std::string::npos);
}

TEST(ServeModels, AGanOfOtherChannelsIsRefusedNamingIt) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("mograd_serve_models_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Sequence take = test::simulated_take(32);
  test::write_editing_model((dir / "model.h5").string(), take, {8, 16});
  InpaintConfig config;
  config.channels = {"jawOpen", "notAChannel"};
  config.frames = 32;
  config.hidden = 8;
  config.layers = 1;
  test::write_gan((dir / "gan.h5").string(), config, 1);
  const std::string e = test::error_of([&] { serve::EditorSession({(dir / "model.h5").string(), {(dir / "gan.h5").string()}, ""}, dir); });
  EXPECT_NE(e.find("animates channel 'notAChannel', which the editing model"), std::string::npos) << e;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mograd
