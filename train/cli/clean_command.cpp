#include "train/cli/clean_command.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <string_view>

#include <fmt/format.h>

#include "tensor/error.h"
#include "tensor/random.h"
#include "train/cli/clean_csv.h"
#include "train/cli/clean_dataset.h"
#include "train/cli/output_path.h"
#include "train/data/dataset_io.h"
#include "train/io/text_file.h"
#include "train/models/cleaner_training.h"
#include "train/cli/number_checks.h"

namespace mograd {
namespace {

// What a stream cannot tell by looking ahead: the rate of an iPhone's Live Link Face takes.
constexpr double kStreamFps = 60.0;

bool ends_with_any(const std::string& path, std::initializer_list<const char*> suffixes) {
  const std::string ext = csv_lower(std::filesystem::path(path).extension().string());
  for (const char* s : suffixes)
    if (ext == s) return true;
  return false;
}

void open_input(std::filebuf& buf, const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail("[clean] {}: is a directory, expected a file", path);
  if (!buf.open(path, std::ios::in | std::ios::binary)) fail("[clean] {}: cannot open: {}", path, std::strerror(errno));
}

// A dataset is an HDF5 file: its signature at the start (where mograd writes it), or, for
// a file that should be one, its name (then read_dataset says what is wrong with it).
bool is_dataset(const std::string& path) {
  std::filebuf buf;
  open_input(buf, path);
  char head[8] = {};
  const bool signed_hdf5 = buf.sgetn(head, 8) == 8 && std::string_view(head, 8) == "\x89HDF\r\n\x1a\n";
  return signed_hdf5 || ends_with_any(path, {".h5", ".hdf5"});
}

WeightFormat format_of(const CleanArgs& a) { return a.bf16 ? WeightFormat::bf16 : WeightFormat::f32; }

void write_stdout(std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0)
    fail("[clean] stdout: cannot write: {}", std::strerror(errno));
}

int clean_stream(Cleaner& model, const CleanArgs& a) {
  if (!a.out.empty() && a.out != "-") fail("[clean] --stream writes to stdout: drop --out {} (or give --out -)", a.out);
  const bool from_stdin = a.in.empty() || a.in == "-";
  std::filebuf file;
  if (!from_stdin) open_input(file, a.in);
  CsvLineReader reader(from_stdin ? std::cin.rdbuf() : &file, from_stdin ? "stdin" : a.in,
                       CsvImportOptions{}.max_line_bytes);
  CsvRowCleaner cleaner(model, read_csv_header_for(reader, model), a.fps > 0 ? a.fps : kStreamFps, format_of(a), a.frame_threads,
                        a.raw);
  write_stdout(cleaner.header().text + "\n");
  clean_csv_rows(reader, cleaner, write_stdout);
  return 0;
}

int clean_csv_file(Cleaner& model, const CleanArgs& a) {
  if (ends_with_any(a.out, {".h5", ".hdf5"}))
    fail("[clean] --out {}: the input is CSV, so the output is CSV too (mograd import makes a dataset of it)", a.out);
  std::filebuf file;
  open_input(file, a.in);
  CsvLineReader reader(&file, a.in, CsvImportOptions{}.max_line_bytes);
  CsvHeader header = read_csv_header_for(reader, model);
  double fps = a.fps;
  if (header.layout == CsvLayout::live_link_face && fps <= 0) {
    // The rate import tells from the whole take (the largest frame number before a second
    // rolls over).
    fps = import_csv(a.in, model.config().channels).sequence.fps;
  }
  std::string text = header.text + "\n";
  CsvRowCleaner cleaner(model, std::move(header), fps, format_of(a), a.frame_threads, a.raw);
  const std::int64_t rows = clean_csv_rows(reader, cleaner, [&](std::string_view row) { text += row; });
  if (rows == 0)
    fail("[clean] {}: has a header (line {}) but no data rows (expected one row per frame)", a.in, cleaner.header().line);
  write_text_atomically(a.out, text);
  fmt::print("{}: {} rows cleaned\n", a.out, rows);
  return 0;
}

int clean_dataset_file(Cleaner& model, const CleanArgs& a) {
  if (ends_with_any(a.out, {".csv", ".txt"}))
    fail("[clean] --out {}: the input is a dataset, so the output is one too (.h5; mograd export writes CSV)", a.out);
  Dataset ds = read_dataset(a.in);
  clean_dataset(model, ds, a.in, format_of(a), a.frame_threads, a.raw);
  write_dataset(a.out, ds);
  std::int64_t frames = 0;
  for (const Sequence& s : ds.sequences) frames += s.frames();
  fmt::print("{}: {} sequences, {} frames cleaned\n", a.out, ds.sequences.size(), frames);
  return 0;
}

}  // namespace

void add_clean_command(CLI::App& app, CleanArgs& a) {
  CLI::App* cmd = app.add_subcommand("clean", "Clean motion capture with a trained cleaner: a dataset, a CSV, or a live CSV stream");
  cmd->add_option("--model", a.model, "The cleaner checkpoint (mograd train cleaner)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--in", a.in,
                  "A dataset (.h5: each sequence's noisy track, or its clean one when it has none) or a CSV (Live Link "
                  "Face or plain, as mograd import reads); with --stream, a CSV read row by row, '-' (the default) for stdin");
  cmd->add_option("--out", a.out,
                  "What to write (atomically): a dataset (noisy = the input, clean = the cleaned track) for a dataset, "
                  "the same CSV layout and columns for a CSV; with --stream, stdout")
      ->check(in_existing_directory());
  cmd->add_flag("--stream", a.stream,
                "Read CSV rows (header first) and write each cleaned row to stdout as it arrives, flushed; errors stop "
                "with the line and column, after the rows already written");
  cmd->add_option("--fps", a.fps,
                  "Frame rate of Live Link Face timecodes (default: told from the whole file; 60, the iPhone's default, "
                  "with --stream, which cannot look ahead)")
      ->check(positive_number());
  cmd->add_option("--frame-threads", a.frame_threads,
                  "Threads each frame is split over (default 1; 2 is faster on an idle 2-core machine, much slower "
                  "when another job holds the second core)")
      ->check(integer_in(1, 64));
  cmd->add_flag("--raw", a.raw,
                "Write the cleaner's estimate as it is (by default it is clipped to the weights' range [0, 1], what an "
                "animation tool takes)");
  cmd->add_flag("--bf16", a.bf16,
                "Stream the network's weights as bfloat16: half the bytes a frame reads (faster on CPUs with "
                "AVX512_BF16); the state and sums stay float32 (docs/benchmarking.md: speed and error beside float32)");
  cmd->footer(
      "The model's channels are matched to the input's by name, case-insensitively, in any order; every other column "
      "(time, head and eye rotations, unknown columns) is passed through unchanged.\n"
      "Example: mograd clean --model m.h5 --stream < take.csv > take_clean.csv");
  refuse_outputs_over_inputs(cmd, {{"--out"}}, {"--model", "--in"});
}

int run_clean(const CleanArgs& a) {
  Generator gen;
  const std::shared_ptr<Cleaner> model = load_cleaner(a.model, gen);
  if (a.stream) return clean_stream(*model, a);
  if (a.in.empty() || a.in == "-") fail("[clean] --in: give the file to clean (stdin is read with --stream)");
  if (a.out.empty() || a.out == "-") fail("[clean] --out: give the file to write (stdout is written with --stream)");
  return is_dataset(a.in) ? clean_dataset_file(*model, a) : clean_csv_file(*model, a);
}

}  // namespace mograd
