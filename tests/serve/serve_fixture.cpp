// Writes the files `mograd serve` is started with in the browser test and the benchmark
// (docs/editor.md): serve_fixture DIR [FRAMES] → DIR/take.h5, DIR/take.csv (the same take as
// a Live Link Face CSV), DIR/second.csv (another take), DIR/model.h5 (an editing model of
// the default, thesis-sized widths), DIR/gan.h5 (no guidance), DIR/gan_keyframes.h5
// (keyframes guidance), DIR/cleaner.h5.
#include <cstdlib>
#include <fmt/format.h>
#include <string>

#include "tests/serve/editor_fixture.h"
#include "train/data/csv.h"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    fmt::print(stderr, "usage: serve_fixture DIR [FRAMES]\n");
    return 2;
  }
  try {
    const std::string dir = argv[1];
    const std::int64_t frames = argc == 3 ? std::atoll(argv[2]) : 202;
    const mograd::Sequence take = mograd::test::simulated_take(frames);
    mograd::test::write_take_dataset(dir + "/take.h5", take);
    mograd::CsvExportOptions llf;
    llf.layout = mograd::CsvLayout::live_link_face;
    const std::vector<std::string> channels = mograd::standard_rig().channel_names();
    mograd::export_csv(dir + "/take.csv", take, channels, llf);
    mograd::export_csv(dir + "/second.csv", mograd::test::simulated_take(frames, 12), channels);
    mograd::test::write_editing_model(dir + "/model.h5", take, mograd::EditingConfig{}.widths);
    mograd::test::write_gan(dir + "/gan.h5");
    mograd::test::write_gan(dir + "/gan_keyframes.h5", mograd::InpaintGuide::keyframes);
    mograd::test::write_cleaner(dir + "/cleaner.h5");
  } catch (const std::exception& e) {
    fmt::print(stderr, "serve_fixture: {}\n", e.what());
    return 1;
  }
  return 0;
}
