// The `mograd` program: one binary, one subcommand per job.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <memory>
#include <vector>
#include <fmt/format.h>

#include "tensor/error.h"
#include "tensor/parallel.h"
#include "train/cli/bench_command.h"
#include "train/cli/clean_command.h"
#include "train/cli/cleaner_eval_command.h"
#include "train/cli/corpus_eval_command.h"
#include "train/cli/cleaner_train_command.h"
#include "train/cli/dataset_commands.h"
#include "train/cli/gradcheck_command.h"
#include "train/cli/inpaint_command.h"
#include "train/cli/inpaint_eval_command.h"
#include "train/cli/inpaint_train_command.h"
#include "train/cli/plot_command.h"
#include "train/cli/edit_command.h"
#include "train/cli/regressor_eval_command.h"
#include "train/cli/regressor_train_command.h"
#include "train/cli/repro_command.h"
#include "train/cli/synth_command.h"
#include "train/dist/rank_session.h"
#include "train/live/live_command.h"
#include "train/loop/ranks.h"
#include "train/loop/stop_signal.h"
#include "train/report/machine.h"
#include "train/serve/serve_command.h"
#include "train/cli/number_checks.h"
#include "train/cli/usage_errors.h"

namespace {

// One row per subcommand: where it hangs in the parser and what runs it.
struct Command {
  CLI::App* app;
  std::function<int()> run;
  bool spreads_over_ranks;  // trains data-parallel or hands out steps under mpirun
};

// Declares a subcommand under `parent` with its own arguments, and keeps the row that runs it.
template <class Args, class Run>
void add(std::vector<Command>& table, CLI::App& parent, void (*declare)(CLI::App&, Args&), Run run,
         bool spreads_over_ranks = false) {
  auto args = std::make_shared<Args>();
  declare(parent, *args);
  CLI::App* app = parent.get_subcommands([](CLI::App*) { return true; }).back();
  table.push_back({app, [args, run] { return run(*args); }, spreads_over_ranks});
}

std::string path_of(const CLI::App* app) {  // e.g. "train regressor"
  std::string path;
  for (; app && app->get_parent(); app = app->get_parent()) path = app->get_name() + (path.empty() ? "" : " " + path);
  return path;
}

// An error as the program prints it: the subcommand first, as a usage error names it, and the
// message without a leading "[<subcommand>] " tag that would repeat it.
std::string error_line(const std::string& command, const std::string& what) {
  if (command.empty()) return what;
  const std::string tag = "[" + command + "] ";
  return command + ": " + (what.starts_with(tag) ? what.substr(tag.size()) : what);
}

}  // namespace

int main(int argc, char** argv) {
  mograd::RankSession ranks(argc, argv);  // joins the MPI job when mpirun started this process
  CLI::App app{"mograd: motion-sequence training on the CPU (Berson 2021's three facial-animation models)", "mograd"};
  app.require_subcommand(1);
  app.fallthrough();  // inherited by every subcommand: --threads may follow it
  app.set_version_flag("--version", "mograd " + mograd::report::build_version());
  int threads = 0;
  app.add_option("--threads", threads, "Worker threads (default: MOGRAD_THREADS, else all cores)")->check(mograd::integer_in(1, 1024));

  std::vector<Command> commands;
  add(commands, app, mograd::add_gradcheck_command, mograd::run_gradcheck);
  add(commands, app, mograd::add_info_command, mograd::run_info);
  add(commands, app, mograd::add_import_command, mograd::run_import);
  add(commands, app, mograd::add_export_command, mograd::run_export);
  add(commands, app, mograd::add_plot_command, mograd::run_plot);
  add(commands, app, mograd::add_synth_command, mograd::run_synth);
  // `train` and `eval` take the model as a subcommand of their own.
  CLI::App* train = app.add_subcommand("train", "Train a model: cleaner (ch. 4), regressor (ch. 5), inpaint (ch. 6)");
  train->require_subcommand(1);
  add(commands, *train, mograd::add_cleaner_train_command, mograd::run_cleaner_train, true);
  add(commands, *train, mograd::add_regressor_train_command, mograd::run_regressor_train, true);
  add(commands, *train, mograd::add_inpaint_train_command, mograd::run_inpaint_train, true);
  CLI::App* eval = app.add_subcommand("eval", "Evaluate a model against the thesis's baselines and tables, or a corpus against real captures");
  eval->require_subcommand(1);
  add(commands, *eval, mograd::add_cleaner_eval_command, mograd::run_cleaner_eval);
  add(commands, *eval, mograd::add_regressor_eval_command, mograd::run_regressor_eval);
  add(commands, *eval, mograd::add_inpaint_eval_command, mograd::run_inpaint_eval);
  add(commands, *eval, mograd::add_corpus_eval_command, mograd::run_corpus_eval);
  add(commands, app, mograd::add_inpaint_command, mograd::run_inpaint);
  add(commands, app, mograd::add_edit_command, mograd::run_edit);
  add(commands, app, mograd::add_bench_command, mograd::run_bench);
  add(commands, app, mograd::add_clean_command, mograd::run_clean);
  add(commands, app, mograd::add_repro_command, mograd::run_repro, true);
  add(commands, app, mograd::add_live_command, mograd::run_live);
  add(commands, app, mograd::add_serve_command, mograd::run_serve);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const std::string message = mograd::usage_error_message(app, e, std::vector<std::string>(argv + 1, argv + argc));
    if (message.empty()) return app.exit(e);  // --help
    if (mograd::ranks().is_root()) fmt::print(stderr, "mograd: error: {}\n", message);
    return mograd::kUsageError;
  }
  std::string running;  // the subcommand's path, once one runs
  try {
    if (threads > 0) mograd::set_num_threads(threads);
    mograd::num_threads();  // surfaces a bad MOGRAD_THREADS as a clear error now
    ranks.require_ranks_agree();
    for (const Command& c : commands) {
      if (!c.app->parsed()) continue;
      running = path_of(c.app);
      if (!c.spreads_over_ranks) mograd::require_one_rank(running);
      return c.run();
    }
  } catch (const mograd::Interrupted& e) {
    if (mograd::ranks().is_root()) fmt::print(stderr, "mograd: {}\n", e.what());  // every rank agreed to stop
    return e.exit_code();
  } catch (const std::exception& e) {
    const std::string message = error_line(running, e.what());
    if (mograd::ranks().size() == 1) {
      fmt::print(stderr, "mograd: error: {}\n", message);
      return 1;
    }
    fmt::print(stderr, "mograd: error (rank {} of {}): {}\n", mograd::ranks().rank(), mograd::ranks().size(), message);
    std::fflush(stderr);
    mograd::ranks().abort(1);  // the other ranks would wait for this one until their timeout
  }
  return 0;
}
