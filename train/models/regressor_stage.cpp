#include "train/models/regressor_stage.h"

#include <numeric>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "optim/adam.h"
#include "optim/schedule.h"
#include "tensor/error.h"
#include "train/loop/data_parallel.h"

namespace mograd {
namespace {

constexpr const char* kPlateauPrefix = "plateau.";

// The checkpoint's optimizer entries hold the Adam state and the schedule's side by side.
void restore(const Checkpoint& c, const std::string& path, const Stage& stage, Optimizer& opt, ReduceLROnPlateau& plateau,
             Generator& gen) {
  load_weights(*stage.module, c, path);
  StateDict adam, schedule;
  for (const auto& [name, t] : c.optimizer) (name.starts_with(kPlateauPrefix) ? schedule : adam)[name] = t;
  load_optimizer_state(opt, adam, path);
  require_step_of(c, opt, path);
  try {
    plateau.load_state_dict(schedule);
  } catch (const Error& e) {
    fail("{}: /optimizer: {}", path, e.what());
  }
  if (!c.rng) fail("{}: no generator state to resume the shuffling from", path);
  gen.set_state(*c.rng);
}

std::vector<std::vector<std::int64_t>> shuffled_batches(std::int64_t n, std::int64_t batch, Generator& gen) {
  std::vector<std::int64_t> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  for (std::int64_t i = n - 1; i > 0; --i) std::swap(order[i], order[gen.below(static_cast<std::uint64_t>(i + 1))]);
  std::vector<std::vector<std::int64_t>> out;
  for (std::int64_t s = 0; s < n; s += batch) out.emplace_back(order.begin() + s, order.begin() + std::min(n, s + batch));
  return out;
}

// A batch's loss, backward run over the stage's chunks: the total and the terms, each
// chunk's weighed by its share of the rows and summed in chunk order.
struct BatchLoss {
  double total = 0.0;
  Metrics terms;
};

BatchLoss chunked_backward(const Stage& stage, DataParallel& parallel, const GroupWindows& batch) {
  const std::int64_t rows = batch.size();
  const auto parts = parallel.run([&](int c) -> DataParallel::Results {
    const ChunkRange r = chunk_range(rows, parallel.chunks(), c);
    if (r.size() == 0) return {};
    std::vector<std::int64_t> idx(static_cast<std::size_t>(r.size()));
    std::iota(idx.begin(), idx.end(), r.begin);
    const StageLoss loss = stage.loss(parallel.replica(c), batch.select(idx));
    if (loss.terms.size() != stage.terms.size())
      fail("[editing] {}: the loss has {} terms, the stage names {}", stage.name, loss.terms.size(), stage.terms.size());
    const double share = static_cast<double>(r.size()) / static_cast<double>(rows);
    backward(mul(loss.total, share));
    DataParallel::Results out{loss.total.item() * share};
    for (const auto& [name, value] : loss.terms) out.push_back(value * share);
    return out;
  });
  BatchLoss sum;
  for (const std::string& name : stage.terms) sum.terms.emplace_back(name, 0.0);
  for (const DataParallel::Results& p : parts) {  // chunk order: the same sum at any thread or rank count
    if (p.empty()) continue;                      // an empty chunk (a batch of fewer rows than chunks)
    sum.total += p.at(0);
    for (std::size_t k = 0; k < sum.terms.size(); ++k) sum.terms[k].second += p.at(k + 1);
  }
  return sum;
}

}  // namespace

StageLoss loss_of(const std::vector<std::pair<std::string, Var>>& terms) {
  StageLoss l;
  for (const auto& [name, v] : terms) {
    l.total = l.total.defined() ? l.total + v : v;
    l.terms.emplace_back(name, v.item());
  }
  return l;
}

std::vector<double> mean_over_batches(const GroupWindows& windows, std::int64_t batch,
                                      const std::function<std::vector<double>(const GroupWindows&)>& batch_values) {
  const std::int64_t n = windows.size();
  if (n == 0) fail("[editing] no validation windows (no validation sequence has a frame)");
  std::vector<double> total;
  for (std::int64_t s = 0; s < n; s += batch) {
    std::vector<std::int64_t> idx(static_cast<std::size_t>(std::min(n, s + batch) - s));
    std::iota(idx.begin(), idx.end(), s);
    const std::vector<double> values = batch_values(windows.select(idx));
    total.resize(values.size(), 0.0);
    for (std::size_t k = 0; k < values.size(); ++k) total[k] += values[k] * static_cast<double>(idx.size());
  }
  for (double& t : total) t /= static_cast<double>(n);
  return total;
}

StageResult fit_stage(const Stage& stage, const GroupWindows& train, std::int64_t batch, std::int64_t max_batches,
                      double lr, const TrainingRunOptions& run_options, Generator& gen) {
  if (train.size() == 0) fail("[editing] {}: no training windows (no training sequence has a frame)", stage.name);
  TrainingRun run(stage.name, run_options);
  DataParallel parallel(*stage.module, stage.replicas, ranks(), ReplicaBuffers::per_chunk);
  Adam opt(stage.trainable, AdamOptions{.lr = lr});
  ReduceLROnPlateau plateau(opt, PlateauOptions{.factor = 0.95, .patience = 5});
  if (run.resumed()) restore(*run.resumed(), TrainingRun::last_path(run_options.out), stage, opt, plateau, gen);
  const std::int64_t frames_per_window = train.controls.size(1);
  // The best epoch's weights, in memory: every rank ends the stage on them, and only rank 0
  // writes the checkpoint (the other ranks may be on machines that do not share its disk).
  StateDict best;

  while (run.next_epoch()) {
    auto batches = shuffled_batches(train.size(), batch, gen);
    if (max_batches > 0 && batches.size() > static_cast<std::size_t>(max_batches)) batches.resize(max_batches);
    double loss_sum = 0.0;
    std::int64_t seen = 0;
    stage.train_mode();
    for (std::size_t b = 0; b < batches.size(); ++b) {
      opt.zero_grad();
      const GroupWindows rows = train.select(batches[b]);
      const BatchLoss loss = chunked_backward(stage, parallel, stage.inputs ? stage.inputs(rows, gen) : rows);
      const auto n = static_cast<std::int64_t>(batches[b].size());
      const double value = loss.total;
      if (run.step_ok(static_cast<std::int64_t>(b) + 1, loss.terms, stage.trainable)) {
        opt.step();
        loss_sum += value * static_cast<double>(n);
        seen += n;
      }
      if (!run.batch_done(static_cast<std::int64_t>(b) + 1, static_cast<std::int64_t>(batches.size()),
                          n * frames_per_window, value))
        break;
    }
    ValidationResult val;
    {
      NoGradGuard no_grad;
      stage.module->eval();
      val = stage.validate();
    }
    plateau.step(val.loss);
    Checkpoint snapshot;
    snapshot.weights = stage.module->state_dict();
    snapshot.optimizer = opt.state_dict();
    for (auto& [k, v] : plateau.state_dict()) snapshot.optimizer[k] = v;
    snapshot.step = opt.steps();
    snapshot.rng = gen.state();
    Metrics metrics{{"loss", loss_sum / static_cast<double>(seen)}, {"lr", opt.lr()}};
    metrics.insert(metrics.end(), val.parts.begin(), val.parts.end());
    StateDict weights;
    for (const auto& [name, t] : snapshot.weights) weights[name] = t.clone();
    if (run.epoch_done(metrics, val.loss, std::move(snapshot))) best = std::move(weights);
  }
  if (run.best_epoch() == 0)
    fail("[editing] {}: no epoch finished within the time budget; give it more (--budget) or fewer stages", stage.name);
  if (best.empty())  // the best epoch is one a resumed run finished: only its checkpoint holds it
    load_weights(*stage.module, load_checkpoint(run_options.out, stage.name), run_options.out);
  else
    stage.module->load_state_dict(best);
  return {run.best_val(), run.best_epoch(), run.epoch(), run.seconds()};
}

}  // namespace mograd
