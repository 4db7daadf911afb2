// The `mograd` program: one binary, one subcommand per job.
#include <CLI/CLI.hpp>
#include <cstdio>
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
#include "train/serve/serve_command.h"
#include "train/cli/number_checks.h"

int main(int argc, char** argv) {
  mograd::RankSession ranks(argc, argv);  // joins the MPI job when mpirun started this process
  CLI::App app{"mograd: motion-sequence training on the CPU (Berson 2021's three facial-animation models)", "mograd"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "Worker threads (default: MOGRAD_THREADS, else all cores)")->check(mograd::integer_in(1, 1024));

  mograd::GradcheckArgs gradcheck;
  mograd::add_gradcheck_command(app, gradcheck);
  mograd::InfoArgs info;
  mograd::add_info_command(app, info);
  mograd::ImportArgs import_args;
  mograd::add_import_command(app, import_args);
  mograd::ExportArgs export_args;
  mograd::add_export_command(app, export_args);
  mograd::PlotArgs plot;
  mograd::add_plot_command(app, plot);
  mograd::SynthArgs synth;
  mograd::add_synth_command(app, synth);

  // `train` and `eval` take the model as a subcommand of their own.
  CLI::App* train = app.add_subcommand("train", "Train a model: cleaner (ch. 4), regressor (ch. 5), inpaint (ch. 6)");
  train->require_subcommand(1);
  CLI::App* eval = app.add_subcommand("eval", "Evaluate a model against the thesis's baselines and tables, or a corpus against real captures");
  eval->require_subcommand(1);
  mograd::CleanerTrainArgs train_cleaner;
  mograd::add_cleaner_train_command(*train, train_cleaner);
  mograd::CleanerEvalArgs eval_cleaner;
  mograd::add_cleaner_eval_command(*eval, eval_cleaner);
  mograd::RegressorTrainArgs train_regressor;
  mograd::add_regressor_train_command(*train, train_regressor);
  mograd::RegressorEvalArgs eval_regressor;
  mograd::add_regressor_eval_command(*eval, eval_regressor);
  mograd::InpaintTrainArgs train_inpaint;
  mograd::add_inpaint_train_command(*train, train_inpaint);
  mograd::InpaintEvalArgs eval_inpaint;
  mograd::add_inpaint_eval_command(*eval, eval_inpaint);
  mograd::CorpusEvalArgs eval_corpus;
  mograd::add_corpus_eval_command(*eval, eval_corpus);
  mograd::InpaintArgs inpaint;
  mograd::add_inpaint_command(app, inpaint);
  mograd::EditArgs edit;
  mograd::add_edit_command(app, edit);
  mograd::BenchArgs bench;
  mograd::add_bench_command(app, bench);
  mograd::CleanArgs clean;
  mograd::add_clean_command(app, clean);
  mograd::ReproArgs repro;
  mograd::add_repro_command(app, repro);
  mograd::LiveArgs live;
  mograd::add_live_command(app, live);
  mograd::ServeArgs serve;
  mograd::add_serve_command(app, serve);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (threads > 0) mograd::set_num_threads(threads);
    mograd::num_threads();  // surfaces a bad MOGRAD_THREADS as a clear error now
    ranks.require_ranks_agree();
    if (!train->got_subcommand("cleaner") && !train->got_subcommand("regressor") && !train->got_subcommand("inpaint") &&
        !app.got_subcommand("repro")) {
      std::string command;  // e.g. "train regressor"
      for (const CLI::App* c = &app; !c->get_subcommands().empty(); c = c->get_subcommands().front())
        command += (command.empty() ? "" : " ") + c->get_subcommands().front()->get_name();
      mograd::require_one_rank(command);
    }
    if (app.got_subcommand("gradcheck")) return mograd::run_gradcheck(gradcheck);
    if (app.got_subcommand("info")) return mograd::run_info(info);
    if (app.got_subcommand("import")) return mograd::run_import(import_args);
    if (app.got_subcommand("export")) return mograd::run_export(export_args);
    if (app.got_subcommand("plot")) return mograd::run_plot(plot);
    if (app.got_subcommand("synth")) return mograd::run_synth(synth);
    if (train->got_subcommand("cleaner")) return mograd::run_cleaner_train(train_cleaner);
    if (eval->got_subcommand("cleaner")) return mograd::run_cleaner_eval(eval_cleaner);
    if (train->got_subcommand("regressor")) return mograd::run_regressor_train(train_regressor);
    if (eval->got_subcommand("regressor")) return mograd::run_regressor_eval(eval_regressor);
    if (train->got_subcommand("inpaint")) return mograd::run_inpaint_train(train_inpaint);
    if (eval->got_subcommand("inpaint")) return mograd::run_inpaint_eval(eval_inpaint);
    if (eval->got_subcommand("corpus")) return mograd::run_corpus_eval(eval_corpus);
    if (app.got_subcommand("inpaint")) return mograd::run_inpaint(inpaint);
    if (app.got_subcommand("edit")) return mograd::run_edit(edit);
    if (app.got_subcommand("clean")) return mograd::run_clean(clean);
    if (app.got_subcommand("bench")) return mograd::run_bench(bench);
    if (app.got_subcommand("repro")) return mograd::run_repro(repro);
    if (app.got_subcommand("live")) return mograd::run_live(live);
    if (app.got_subcommand("serve")) return mograd::run_serve(serve);
  } catch (const mograd::Interrupted& e) {
    if (mograd::ranks().is_root()) fmt::print(stderr, "mograd: {}\n", e.what());  // every rank agreed to stop
    return e.exit_code();
  } catch (const std::exception& e) {
    if (mograd::ranks().size() == 1) {
      fmt::print(stderr, "mograd: error: {}\n", e.what());
      return 1;
    }
    fmt::print(stderr, "mograd: error (rank {} of {}): {}\n", mograd::ranks().rank(), mograd::ranks().size(), e.what());
    std::fflush(stderr);
    mograd::ranks().abort(1);  // the other ranks would wait for this one until their timeout
  }
  return 0;
}
