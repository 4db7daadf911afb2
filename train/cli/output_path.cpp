#include "train/cli/output_path.h"

#include <filesystem>
#include <fmt/format.h>

#include "tensor/error.h"
#include "train/io/atomic_file.h"
#include "train/loop/training_run.h"

namespace mograd {
namespace {

// A CLI11 validator whose message is the mograd::Error `check` throws: the one the atomic
// writer would give at write time.
CLI::Validator validator(const std::function<void(const std::string&)>& check, const std::string& description) {
  return CLI::Validator(
      [check](const std::string& path) -> std::string {
        if (path == "-") return {};
        try {
          check(path);
        } catch (const Error& e) {
          return e.what();
        }
        return {};
      },
      "PATH", description);
}

// The values an option was given on the command line ("-" left out).
std::vector<std::string> given(CLI::App* cmd, const std::string& name) {
  std::vector<std::string> out;
  for (const std::string& v : cmd->get_option(name)->results())
    if (v != "-") out.push_back(v);
  return out;
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec) && !ec;
}

// `output` (named `what`) against every input option's files.
void check_against_inputs(CLI::App* cmd, const std::string& what, const std::string& output,
                          const std::vector<std::string>& inputs) {
  for (const std::string& input : inputs)
    for (const std::string& file : given(cmd, input))
      if (same_file(output, file))
        throw CLI::ValidationError(fmt::format("{} is the same file as {} {}: writing it would destroy the input "
                                               "(give {} another path)",
                                               what, input, file, what.substr(0, what.find(' '))));
}

}  // namespace

const CLI::Validator& in_existing_directory() {
  static const CLI::Validator check = validator(require_directory_of, "in an existing directory");
  return check;
}

const CLI::Validator& a_file_to_replace() {
  static const CLI::Validator check = validator(
      [](const std::string& path) {
        require_directory_of(path);
        require_replaceable(path, "a training's checkpoint is resumed from, with its side files beside it");
      },
      "a file in an existing directory");
  return check;
}

void refuse_outputs_over_inputs(CLI::App* cmd, std::vector<OutputOption> outputs, std::vector<std::string> inputs) {
  cmd->final_callback([cmd, outputs = std::move(outputs), inputs = std::move(inputs)] {
    for (const OutputOption& o : outputs)
      for (const std::string& out : given(cmd, o.name)) {
        if (o.written) check_against_inputs(cmd, fmt::format("{} {}", o.name, out), out, inputs);
        if (!o.side) continue;
        for (const std::string& side : o.side(out))
          check_against_inputs(cmd, fmt::format("{} {}'s side file {}", o.name, out, side), side, inputs);
      }
  });
}

std::vector<std::string> training_side_files(const std::string& out) {
  return {TrainingRun::last_path(out), TrainingRun::log_path(out)};
}

}  // namespace mograd
