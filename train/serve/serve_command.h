#pragma once
// `mograd serve`: the thesis's interactive editor (Fig. 5.14) in the browser. Loads an
// editing model (and optionally inpainting GANs and a cleaner) and a take, and serves the
// editor's page on a local address until interrupted (docs/editor.md).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace mograd {

struct ServeArgs {
  std::string model, in, seq, cleaner, root = ".", host = "127.0.0.1";
  std::vector<std::string> gans;
  int port = 8080;
};

void add_serve_command(CLI::App& app, ServeArgs& args);
int run_serve(const ServeArgs& args);

}  // namespace mograd
