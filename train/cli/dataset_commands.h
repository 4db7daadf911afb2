#pragma once
// `mograd info`, `mograd import` and `mograd export`: what a dataset holds, and CSV in and out.
#include <CLI/CLI.hpp>
#include <string>

namespace mograd {

struct InfoArgs {
  std::string path;
  bool json = false;
  bool stats = false;
  bool cpu = false;
  bool sequences = false;  // text: a row per sequence too (JSON always has them)
};

struct ImportArgs {
  std::string csv, out, layout = "auto", subject, split = "train", group, id;
  double fps = 0.0;
  bool as_noisy = false;
};

struct ExportArgs {
  std::string in, out, seq, layout = "plain";
  bool noisy = false;
};

void add_info_command(CLI::App& app, InfoArgs& args);
void add_import_command(CLI::App& app, ImportArgs& args);
void add_export_command(CLI::App& app, ExportArgs& args);
int run_info(const InfoArgs& args);
int run_import(const ImportArgs& args);
int run_export(const ExportArgs& args);

}  // namespace mograd
