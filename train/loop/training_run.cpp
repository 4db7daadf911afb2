#include "train/loop/training_run.h"

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <limits>
#include <sstream>

#include "tensor/error.h"
#include "train/data/channel_match.h"
#include "train/io/atomic_file.h"
#include "train/io/checkpoint_config.h"
#include "train/io/file_digest.h"
#include "train/io/text_file.h"
#include "train/loop/nonfinite_guard.h"
#include "train/loop/ranks.h"

namespace mograd {
namespace {

std::string stem_of(const std::string& out) {
  const std::string ext = ".h5";
  if (out.size() > ext.size() && out.compare(out.size() - ext.size(), ext.size(), ext) == 0)
    return out.substr(0, out.size() - ext.size());
  return out;
}

// The log rows of the epochs a resumed run keeps (epoch ≤ `epoch`), and its header.
void read_log(const std::string& path, std::int64_t epoch, std::vector<std::string>& header,
              std::vector<std::string>& rows) {
  std::ifstream in(path);
  if (!in) return;  // a run without a log (it was removed) starts a new one
  std::string line;
  if (std::getline(in, line)) {
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) header.push_back(cell);
  }
  while (std::getline(in, line)) {
    const std::int64_t e = std::atoll(line.c_str());
    if (e >= 1 && e <= epoch) rows.push_back(line);
  }
}

// A metric's cell in the log: empty when it has no value (an epoch whose every batch was
// skipped has no mean loss; a diverged model's validation loss), never "nan" or "inf".
std::string log_cell(double value) { return std::isfinite(value) ? fmt::format("{:.9g}", value) : std::string(); }

}  // namespace

std::string TrainingRun::last_path(const std::string& out) { return stem_of(out) + ".last.h5"; }
std::string TrainingRun::log_path(const std::string& out) { return stem_of(out) + ".log.csv"; }

TrainingRun::TrainingRun(std::string model, TrainingRunOptions options)
    : model_(std::move(model)),
      options_(std::move(options)),
      progress_(options_.quiet, /*plain_interval_s=*/0.0),
      best_val_(std::numeric_limits<double>::infinity()),
      start_(std::chrono::steady_clock::now()) {
  if (options_.out.empty()) fail("[train] no output checkpoint given (--out)");
  if (options_.epochs < 1) fail("[train] epochs must be at least 1, got {}", options_.epochs);
  require_directory_of(options_.out);
  for (const std::string& file : {options_.out, last_path(options_.out), log_path(options_.out)})
    require_replaceable(file, "a training's checkpoint, <out>.last.h5 and <out>.log.csv are files it resumes from");
  if (!options_.resume) return;
  const std::string last = last_path(options_.out);
  if (!std::filesystem::exists(last)) fail("{}: nothing to resume (no such file; train without --resume first)", last);
  require_same_on_every_rank(file_digest(last), fmt::format("the checkpoint to resume, {},", last));
  resumed_ = load_checkpoint(last, model_);
  epoch_ = epoch_on_disk_ = resumed_->epoch;
  best_epoch_ = static_cast<std::int64_t>(config_int(resumed_->config, "run.best_epoch", last, 0, resumed_->epoch));
  // "inf" while no epoch had a finite validation loss (best_epoch 0); a number once one had.
  const std::string& best_val = config_value(resumed_->config, "run.best_val", last);
  best_val_ = best_epoch_ == 0 && best_val == "inf"
                  ? HUGE_VAL
                  : config_real(resumed_->config, "run.best_val", last, -HUGE_VAL, HUGE_VAL,
                                "a finite validation loss (inf only before any epoch had one)");
  seconds_before_ = config_real(resumed_->config, "run.seconds", last, 0.0, HUGE_VAL, "seconds >= 0");
  if (!options_.channels.empty() && resumed_->config.count("run.channels"))
    require_same_channels(config_names(resumed_->config, "run.channels", last), last, options_.channels, options_.data);
  read_log(log_path(options_.out), epoch_, log_header_, log_rows_);
  progress_.line(fmt::format("resuming {} after epoch {} (best val_loss {:.6g} at epoch {})", last, epoch_, best_val_,
                             best_epoch_));
}

double TrainingRun::seconds() const {
  return seconds_before_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

bool TrainingRun::next_epoch() {
  if (epoch_ >= options_.epochs) return false;
  const bool budget_spent = options_.max_seconds > 0 && seconds() >= options_.max_seconds;
  if (as_rank_0_says(budget_spent, fmt::format("the time budget's check before epoch {}", epoch_ + 1))) {
    progress_.line(fmt::format("time budget of {} spent after epoch {}", format_duration(options_.max_seconds), epoch_));
    return false;
  }
  if (options_.patience > 0 && best_epoch_ > 0 && epoch_ - best_epoch_ >= options_.patience) {
    progress_.line(fmt::format("no better validation loss for {} epochs: stopping", options_.patience));
    return false;
  }
  ++epoch_;
  epoch_start_ = std::chrono::steady_clock::now();
  epoch_frames_ = 0;
  skipped_in_epoch_ = 0;
  return true;
}

bool TrainingRun::step_ok(std::int64_t batch, const Metrics& terms, const NamedParameters& params,
                          const std::string& step) {
  poison_gradient_for_test(epoch_, batch, step, params);
  const std::string bad = nonfinite_in_step(terms, params);
  if (bad.empty()) {
    skipped_in_a_row_ = 0;
    return true;
  }
  const std::string where = fmt::format("[train {}] epoch {} batch {}{}", model_, epoch_, batch,
                                        step.empty() ? "" : " (" + step + ")");
  const std::string kept =
      epoch_on_disk_ > 0 ? fmt::format("the last good checkpoint {} (epoch {}) is untouched", last_path(options_.out),
                                       epoch_on_disk_)
                         : std::string("this run has written no checkpoint yet");
  if (!options_.skip_nonfinite)
    fail("{}: not finite: {}; stopped before the optimizer step, {} (--skip-nonfinite skips such batches)", where, bad,
         kept);
  if (++skipped_in_a_row_ > kMaxSkippedInARow)
    fail("{}: not finite: {}; {} batches in a row were, so skipping cannot help; stopped, {}", where, bad,
         skipped_in_a_row_, kept);
  ++skipped_in_epoch_;
  progress_.line(fmt::format("{}: skipped, not finite: {}", where, bad));
  return false;
}

bool TrainingRun::batch_done(std::int64_t batch, std::int64_t batches, std::int64_t frames, double loss) {
  batches_in_epoch_ = batches;
  last_batch_ = batch;
  epoch_frames_ += frames;
  const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start_).count();
  const double left = batch > 0 ? spent * static_cast<double>(batches - batch) / static_cast<double>(batch) : NAN;
  progress_.update(fmt::format("epoch {}/{}  batch {}/{}  loss {:.5g}  {} frames/s  epoch ends in ~{}{}", epoch_,
                               options_.epochs, batch, batches, loss, format_rate(epoch_frames_ / std::max(spent, 1e-9)),
                               format_duration(left), skipped_in_epoch_ ? fmt::format("  ({} skipped)", skipped_in_epoch_) : ""));
  return !on_any_rank(StopSignals::requested() != 0, fmt::format("the end of epoch {} batch {}", epoch_, batch));
}

bool TrainingRun::epoch_done(const Metrics& train_metrics, double val_loss, Checkpoint snapshot) {
  const bool best = val_loss < best_val_;
  if (best) {
    best_val_ = val_loss;
    best_epoch_ = epoch_;
  }
  const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start_).count();
  snapshot.model = model_;
  snapshot.epoch = epoch_;
  snapshot.config["run.best_val"] = fmt::format("{:.17g}", best_val_);
  snapshot.config["run.best_epoch"] = std::to_string(best_epoch_);
  snapshot.config["run.seconds"] = fmt::format("{:.3f}", seconds());
  if (!options_.channels.empty()) snapshot.config["run.channels"] = fmt::format("{}", fmt::join(options_.channels, ","));
  // Best first: were the run killed between the two writes, the resumable state (last)
  // would be older than the best, never claim a best that was not saved.
  if (ranks().is_root()) {
    if (best) save_checkpoint(options_.out, snapshot);
    save_checkpoint(last_path(options_.out), snapshot);
  }
  epoch_on_disk_ = epoch_;

  std::vector<std::string> header{"epoch", "seconds"};
  std::string row = fmt::format("{},{:.3f}", epoch_, seconds());
  for (const auto& [name, value] : train_metrics) {
    header.push_back(name);
    row += fmt::format(",{}", log_cell(value));
  }
  header.push_back("val_loss");
  header.push_back("best");
  row += fmt::format(",{},{}", log_cell(val_loss), best ? 1 : 0);
  if (!log_header_.empty() && log_header_ != header)
    fail("{}: the log's columns changed between epochs (a resumed run must train the same model)",
         log_path(options_.out));
  log_header_ = std::move(header);
  log_rows_.push_back(std::move(row));
  if (ranks().is_root()) write_log();

  std::string summary = fmt::format("epoch {}/{}  {}", epoch_, options_.epochs, format_duration(spent));
  for (const auto& [name, value] : train_metrics) summary += fmt::format("  {} {:.5g}", name, value);
  summary += fmt::format("  {} frames/s  val_loss {:.5g}", format_rate(epoch_frames_ / std::max(spent, 1e-9)), val_loss);
  if (val_reference_) summary += fmt::format(" ({} {:.5g})", val_reference_->first, val_reference_->second);
  if (best) summary += "  (best, saved)";
  if (skipped_in_epoch_ > 0) summary += fmt::format("  skipped {} non-finite batches", skipped_in_epoch_);
  progress_.line(summary);
  int signal = StopSignals::requested();
  // A rank the signal did not reach stops with those it did, as if it had had SIGTERM.
  if (on_any_rank(signal != 0, fmt::format("the end of epoch {}", epoch_)) && signal == 0) signal = SIGTERM;
  if (signal != 0)
    throw Interrupted(signal, fmt::format("interrupted by {} in epoch {} after batch {} of {}: saved {}{}; continue "
                                          "with the same command and --resume",
                                          signal_name(signal), epoch_, last_batch_, batches_in_epoch_,
                                          last_path(options_.out), best ? fmt::format(" and {}", options_.out) : ""));
  return best;
}

void TrainingRun::write_log() const {
  std::string text;
  for (std::size_t i = 0; i < log_header_.size(); ++i) text += (i ? "," : "") + log_header_[i];
  text += '\n';
  for (const std::string& row : log_rows_) text += row + '\n';
  write_text_atomically(log_path(options_.out), text);
}

}  // namespace mograd
