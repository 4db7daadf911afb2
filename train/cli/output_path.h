#pragma once
// The checks every option naming a file to write carries (--out, --plot, --svg, …), made
// while CLI11 parses the command line, so that a mistake is an error at once, not after a
// training, a cleaning or an evaluation whose result could then not be written:
//   - in_existing_directory: the directory it goes in exists, and it is nothing an output
//     may go over (a directory, block device or socket; atomic_file.h). "-" (standard
//     output) passes.
//   - a_file_to_replace: the same, and not a device or FIFO either (a training's checkpoint,
//     which is resumed from and has side files beside it).
//   - refuse_outputs_over_inputs: no output (or a side file written beside one) is the same
//     file as one of the command's inputs, through any symbolic or hard links: writing it
//     would destroy what the command reads.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace mograd {

const CLI::Validator& in_existing_directory();
const CLI::Validator& a_file_to_replace();

// The files a command writes beside an output (a training's <out>.last.h5 and <out>.log.csv).
using SideFiles = std::function<std::vector<std::string>(const std::string& output)>;

struct OutputOption {
  std::string name;  // "--out"
  SideFiles side = {};
  // False for an option whose own file is not written, only its side files: `eval cleaner`'s
  // --model (the baselines trained beside it) and --plots (a directory of figures).
  bool written = true;
};

// Once `cmd` is parsed (before it runs), fails naming both options when a file given to an
// output option, or one of its side files, is the same file (device and inode) as one given
// to an input option. Options not given are skipped, and so is "-".
void refuse_outputs_over_inputs(CLI::App* cmd, std::vector<OutputOption> outputs, std::vector<std::string> inputs);

// A training's side files: TrainingRun::last_path and log_path.
std::vector<std::string> training_side_files(const std::string& out);

}  // namespace mograd
