#pragma once
// `mograd gradcheck [OP...]`: every registered op (or the named ones) at each order it
// supports; one row per op and order; non-zero exit when any check fails.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace mograd {

struct GradcheckArgs {
  std::vector<std::string> ops;  // empty: all
  bool json = false;
  int max_order = 2;
};

void add_gradcheck_command(CLI::App& app, GradcheckArgs& args);
// Returns the process exit code.
int run_gradcheck(const GradcheckArgs& args);

}  // namespace mograd
