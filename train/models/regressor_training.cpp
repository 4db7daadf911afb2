#include "train/models/regressor_training.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <set>

#include "autograd/ops.h"
#include "layers/unet.h"
#include "layers/losses.h"
#include "optim/regularization.h"
#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/data/windows.h"
#include "train/loop/data_parallel.h"
#include "train/loop/memory_budget.h"
#include "train/loop/ranks.h"
#include "train/models/regressor.h"
#include "train/models/regressor_stage.h"

namespace mograd {
namespace {

// The stages' names: <group>.<stage> in the logs and under M.runs/ (regressor_run_files).
constexpr const char* kRegressorStage = "regressor";
constexpr const char* kAutoencoderStage = "autoencoder";
constexpr const char* kHoldenAutoencoderStage = "holden_autoencoder";
constexpr const char* kHoldenRegressorStage = "holden_regressor";

NamedParameters parameters_under(Module& m, const std::string& prefix) {
  return filter_parameters(m.named_parameters(), [&](const std::string& name, const Var&) { return name.starts_with(prefix); });
}

Var weight_penalty(const NamedParameters& params, double beta) { return mul(l2_penalty(params, weights_only), beta); }

// The group's L_distance distances over its own channels, the other groups' held at 0 (the
// standard rig's lip and eyelid gaps move with their own group's channels only); an empty
// map when the group has none.
DistanceMap closeness_map(const EditingLayout& layout, const GroupLayout& g) {
  if (g.closeness.empty()) return {};
  return layout.rig_distances.select(g.closeness).select_channels(g.channels);
}

// The MSE of the distances between x_out and x_gt over the real frames.
Var distance_loss(const Var& out, const Var& target, const DistanceMap& map, const Tensor& valid) {
  const Var squared = reshape(square(map(out) - map(target)), {-1, map.num_distances()});  // [B·T, M]
  return valid.defined() ? masked_mean(squared, valid.reshape({-1, 1})) : mean(squared);
}

// A validation loss that is one MSE against the targets, over batches.
ValidationResult validation_mse(const GroupWindows& val, std::int64_t batch, const std::function<Var(const GroupWindows&)>& predict) {
  return {mean_over_batches(val, batch, [&](const GroupWindows& b) { return std::vector{window_mse(predict(b), Var(b.targets), b.valid).item()}; })[0], {}};
}

// `chunks` networks of g's architecture, for a stage's chunks (regressor_stage.h).
template <class Net, class Options>
std::vector<std::shared_ptr<Module>> replicas_of(const GroupLayout& g, const Options& options, int chunks) {
  Generator unused(0);  // the replicas' initial weights: overwritten before every step
  std::vector<std::shared_ptr<Module>> out;
  for (int c = 0; c < chunks; ++c)
    out.push_back(std::make_shared<Net>(static_cast<std::int64_t>(g.controls.size()), static_cast<std::int64_t>(g.channels.size()),
                                        unused, options));
  return out;
}

std::string stem_of(const std::string& out) {
  return out.ends_with(".h5") ? out.substr(0, out.size() - 3) : out;
}

// Shares the remaining time budget among the stages still to run, by their weight.
class Budget {
 public:
  Budget(double total, double weights) : total_(total), weights_left_(weights), start_(std::chrono::steady_clock::now()) {}
  double for_stage(double weight) {
    const double left = weights_left_;
    weights_left_ -= weight;
    if (total_ <= 0) return 0.0;
    const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return std::max(1.0, (total_ - spent) * weight / left);
  }

 private:
  double total_, weights_left_;
  std::chrono::steady_clock::time_point start_;
};

struct Context {
  const RegressorTrainOptions& o;
  const EditingLayout& layout;
  std::string runs_dir;
  Budget budget;
  Generator& gen;
  std::map<std::string, std::string> results;  // config entries: each stage's best val and epoch

  TrainingRunOptions run_options(const std::string& stage, double weight) {
    TrainingRunOptions r;
    r.out = runs_dir + "/" + stage + ".h5";
    r.epochs = o.epochs;
    r.max_seconds = budget.for_stage(weight);
    r.patience = o.patience;
    r.resume = o.resume && std::filesystem::exists(TrainingRun::last_path(r.out));
    // A rank that would start a stage afresh beside ranks that resume it would meet them in
    // different exchanges (M.runs/ not shared or copied to its machine): refused by name.
    if (o.resume)
      require_same_on_every_rank(r.resume ? "present" : "absent",
                                 fmt::format("whether {} exists (to resume the stage)", TrainingRun::last_path(r.out)));
    r.quiet = o.quiet;
    r.skip_nonfinite = o.skip_nonfinite;
    r.data = o.data;
    r.channels = layout.channels;  // a stage's weights do not say which channels they were trained on
    return r;
  }
  void fit(const Stage& stage, const GroupWindows& train, double weight) {
    if (!o.quiet) fmt::print("{}\n", stage.name);
    const StageResult r = fit_stage(stage, train, o.batch, o.max_batches_per_epoch, o.lr, run_options(stage.name, weight), gen);
    results["stage." + stage.name] = fmt::format("best val {:.6g} at epoch {} of {}, {:.1f} s", r.best_val, r.best_epoch, r.epochs, r.seconds);
  }
};

void train_ours(Context& ctx, GroupEditor& net, const GroupLayout& g, const GroupWindows& train, const GroupWindows& val,
                double weight) {
  const RegressorTrainOptions& o = ctx.o;
  const std::string name = face_group_name(g.group);
  const auto replicas = replicas_of<GroupEditor>(
      g, UNetOptions{.widths = o.architecture.widths, .blocks_per_level = o.architecture.blocks_per_level}, o.chunks);
  Stage reg;
  reg.name = fmt::format("{}.{}", name, kRegressorStage);
  reg.module = &net;
  reg.trainable = parameters_under(net, "regressor.");
  reg.train_mode = [&] { net.train(); };
  reg.loss = [&](Module& m, const GroupWindows& b) {
    auto& replica = dynamic_cast<GroupEditor&>(m);
    return loss_of({{"mse", window_mse(replica.regressor()(Var(b.controls)), Var(b.targets), b.valid)},
                    {"penalty", weight_penalty(parameters_under(replica, "regressor."), o.beta)}});
  };
  reg.terms = {"mse", "penalty"};
  reg.replicas = replicas;
  reg.validate = [&] { return validation_mse(val, o.batch, [&](const GroupWindows& b) { return net.regressor()(Var(b.controls)); }); };
  ctx.fit(reg, train, weight / 2);

  net.stack();
  net.stacked_regressor().requires_grad(false);
  const DistanceMap map = closeness_map(ctx.layout, g);
  // The validation noise is drawn once, so that every epoch is judged on the same inputs.
  Generator val_noise(o.seed ^ 0x5a17ULL);
  const GroupWindows noisy_val{salt_and_pepper(val.controls, ctx.layout, g, o.noise, val_noise), val.targets, val.valid};
  auto full = [&](GroupEditor& n, const Tensor& controls) { return n.autoencoder()(n.stacked_regressor()(Var(controls))); };
  // MSE and L_distance of the full system's output, over the real frames.
  auto terms = [&](GroupEditor& n, const GroupWindows& b) {
    const Var out = full(n, b.controls);
    return std::pair{window_mse(out, Var(b.targets), b.valid),
                     map.num_distances() > 0 ? distance_loss(out, Var(b.targets), map, b.valid) : Var(Tensor::scalar(0.0))};
  };
  Stage ae;
  ae.name = fmt::format("{}.{}", name, kAutoencoderStage);
  ae.module = &net;
  ae.trainable = parameters_under(net, "autoencoder.");
  // The frozen regressor stays in training mode, so that its BatchNorm statistics follow the
  // noisy inputs, unless asked to keep those of stage 1.
  ae.train_mode = [&] {
    net.train();
    if (!o.track_stacked_statistics) net.stacked_regressor().eval();
  };
  ae.inputs = [&](const GroupWindows& b, Generator& gen) {
    return GroupWindows{salt_and_pepper(b.controls, ctx.layout, g, o.noise, gen), b.targets, b.valid};
  };
  ae.loss = [&](Module& m, const GroupWindows& b) {
    const auto [mse, distance] = terms(dynamic_cast<GroupEditor&>(m), b);
    return loss_of({{"mse", mse}, {"alpha_distance", mul(distance, o.alpha)}});
  };
  ae.terms = {"mse", "alpha_distance"};
  ae.replicas = replicas;
  // Judged on the training objective; the log also shows the MSE on the unedited controls.
  ae.validate = [&] {
    const std::vector<double> noisy = mean_over_batches(noisy_val, o.batch, [&](const GroupWindows& b) {
      const auto [mse, distance] = terms(net, b);
      return std::vector{mse.item(), distance.item()};
    });
    const double clean = validation_mse(val, o.batch, [&](const GroupWindows& b) { return full(net, b.controls); }).loss;
    return ValidationResult{noisy[0] + o.alpha * noisy[1], {{"val_mse", noisy[0]}, {"val_distance", noisy[1]}, {"val_clean_mse", clean}}};
  };
  ctx.fit(ae, train, weight / 2);
}

void train_holden(Context& ctx, HoldenNet& net, const GroupLayout& g, const GroupWindows& train, const GroupWindows& val,
                  double weight) {
  const RegressorTrainOptions& o = ctx.o;
  const std::string name = face_group_name(g.group);
  auto reconstruct = [&](HoldenNet& n, const Tensor& x) { return n.decode(n.encode(Var(x))); };
  auto autoencoder_parameters = [](Module& n) {
    return filter_parameters(n.named_parameters(), [](const std::string& name, const Var&) { return !name.starts_with("regressor."); });
  };
  const auto replicas = replicas_of<HoldenNet>(g, o.architecture.holden, o.chunks);
  Stage ae;
  ae.name = fmt::format("{}.{}", name, kHoldenAutoencoderStage);
  ae.module = &net;
  ae.trainable = autoencoder_parameters(net);
  ae.train_mode = [&] { net.train(); };
  ae.loss = [&](Module& m, const GroupWindows& b) {
    auto& replica = dynamic_cast<HoldenNet&>(m);
    return loss_of({{"mse", window_mse(reconstruct(replica, b.targets), Var(b.targets), b.valid)},
                    {"penalty", weight_penalty(autoencoder_parameters(replica), o.beta)}});
  };
  ae.terms = {"mse", "penalty"};
  ae.replicas = replicas;
  ae.validate = [&] { return validation_mse(val, o.batch, [&](const GroupWindows& b) { return reconstruct(net, b.targets); }); };
  ctx.fit(ae, train, weight / 2);

  net.encoder().requires_grad(false);
  net.decoder().requires_grad(false);
  Stage reg;
  reg.name = fmt::format("{}.{}", name, kHoldenRegressorStage);
  reg.module = &net;
  reg.trainable = parameters_under(net, "regressor.");
  reg.train_mode = [&] { net.train(); };
  reg.loss = [&](Module& m, const GroupWindows& b) {
    auto& replica = dynamic_cast<HoldenNet&>(m);
    Var code;
    {
      NoGradGuard no_grad;  // per thread: the other chunks keep recording
      code = replica.encode(Var(b.targets));
    }
    return loss_of({{"mse", window_mse(replica.regress(Var(b.controls)), code, b.valid)},
                    {"penalty", weight_penalty(parameters_under(replica, "regressor."), o.beta)}});
  };
  reg.terms = {"mse", "penalty"};
  reg.replicas = replicas;
  // Judged where it matters, on the animation the decoder makes of the regressed code.
  reg.validate = [&] {
    return validation_mse(val, o.batch, [&](const GroupWindows& b) { return net.run(Var(b.controls), EditingMethod::holden); });
  };
  ctx.fit(reg, train, weight / 2);
}

// What the U-Nets of `widths` take trained: per group the regressor, its stacked copy and the
// autoencoder, each weight with a gradient and Adam's two moments, and each chunk's replica
// of a stage's network with its weights and gradients (rough, and more than they take).
double unet_training_bytes(const EditingLayout& layout, const UNetOptions& unet, int chunks) {
  double parameters = 0;
  for (const GroupLayout& g : layout.groups) {
    const auto in = static_cast<std::int64_t>(g.controls.size()), out = static_cast<std::int64_t>(g.channels.size());
    parameters += 2 * unet_parameter_count(in, out, unet) + unet_parameter_count(out, out, unet);
  }
  return 4.0 * parameters * (4.0 + 2.0 * chunks);
}

// Refuses U-Nets too large for the memory there is, before building them (which would end
// in std::bad_alloc), naming --widths and --blocks and the widest that fits.
void require_unets_fit(const EditingLayout& layout, const RegressorTrainOptions& o) {
  if (o.architecture.system != EditingArchitecture::ours) return;
  const UNetOptions asked{.widths = o.architecture.widths, .blocks_per_level = o.architecture.blocks_per_level};
  const double needed = unet_training_bytes(layout, asked, o.chunks);
  const auto available = static_cast<double>(available_memory_bytes());
  if (needed <= available) return;
  // The widths scaled down by the largest factor that fits (found by bisection).
  const auto scaled = [&](double f) {
    UNetOptions u = asked;
    for (std::int64_t& w : u.widths) w = std::max<std::int64_t>(1, static_cast<std::int64_t>(static_cast<double>(w) * f));
    return u;
  };
  double lo = 0, hi = 1;
  for (int i = 0; i < 60; ++i) {
    const double mid = (lo + hi) / 2;
    (unet_training_bytes(layout, scaled(mid), o.chunks) <= available ? lo : hi) = mid;
  }
  const UNetOptions widest = scaled(lo);
  const std::string advice =
      unet_training_bytes(layout, widest, o.chunks) <= available
          ? fmt::format("the widest that fits with --blocks {} is --widths {}", asked.blocks_per_level, fmt::join(widest.widths, ","))
          : fmt::format("not even --widths {} fits with --blocks {}", fmt::join(widest.widths, ","), asked.blocks_per_level);
  require_memory(needed,
                 fmt::format("[train regressor] the U-Nets of --widths {} --blocks {} (a regressor, its stacked copy and an "
                             "autoencoder for each of {} face groups, trained with Adam over {} chunk{})",
                             fmt::join(asked.widths, ","), asked.blocks_per_level, layout.groups.size(), o.chunks,
                             o.chunks == 1 ? "" : "s"),
                 advice);
}

}  // namespace

std::vector<Sequence> group_sequences(const Dataset& ds, const std::string& group) {
  std::vector<Sequence> out;
  for (const Sequence& s : ds.sequences)
    if (group.empty() || s.group == group) out.push_back(s);
  if (out.empty()) {
    std::set<std::string> groups;
    for (const Sequence& s : ds.sequences) groups.insert(s.group);
    fail("no sequences of group '{}' (the dataset has {})", group, fmt::join(groups, ", "));
  }
  return out;
}

std::vector<Sequence> with_subjects(const std::vector<Sequence>& sequences, const std::vector<std::string>& subjects, bool keep) {
  std::vector<Sequence> out;
  for (const Sequence& s : sequences)
    if ((std::find(subjects.begin(), subjects.end(), s.subject) != subjects.end()) == keep) out.push_back(s);
  return out;
}

std::vector<std::string> test_subjects(const Dataset& ds, const std::string& group) {
  std::set<std::string> out;
  for (const Sequence& s : group_sequences(ds, group))
    if (s.split == "test") out.insert(s.subject);
  return {out.begin(), out.end()};
}

std::vector<std::string> regressor_run_files(const std::string& out) {
  std::vector<std::string> files;
  for (FaceGroup g : {FaceGroup::eyelids, FaceGroup::upper_face, FaceGroup::lower_face})
    for (const char* stage : {kRegressorStage, kAutoencoderStage, kHoldenAutoencoderStage, kHoldenRegressorStage}) {
      const std::string h5 = fmt::format("{}.runs/{}.{}.h5", stem_of(out), face_group_name(g), stage);
      files.insert(files.end(), {h5, TrainingRun::last_path(h5), TrainingRun::log_path(h5)});
    }
  return files;
}

std::unique_ptr<EditingSystem> train_editing_system(const Dataset& ds, const RegressorTrainOptions& o) {
  if (!ds.rig) fail("the dataset has no rig: the control curves are distances measured on it");
  if (o.out.empty()) fail("[train] no output model given (--out)");
  if (!(o.noise >= 0.0 && o.noise <= 1.0)) fail("--noise must be in [0, 1], got {}", o.noise);
  if (o.batch < 1) fail("--batch must be at least 1, got {}", o.batch);
  if (o.chunks < 1) fail("--chunks must be at least 1, got {}", o.chunks);
  require_chunks_for_ranks(o.chunks);
  const std::vector<Sequence> all = group_sequences(ds, o.group);
  const std::vector<std::string> known = subjects(all);
  for (const std::string& s : o.heldout)
    if (std::find(known.begin(), known.end(), s) == known.end())
      fail("held-out subject '{}' has no '{}' sequence (subjects: {})", s, o.group, fmt::join(known, ", "));
  Generator gen(o.seed + 1);
  const SequenceSplit split = split_train_val(with_subjects(all, o.heldout, false), o.train_share, gen);
  const Rig rig = Rig::from_data(*ds.rig, ds.channels);
  EditingLayout layout = make_editing_layout(rig, split.train);
  require_unets_fit(layout, o);
  Generator init(o.seed);
  auto system = std::make_unique<EditingSystem>(layout, o.architecture, init);

  const std::string runs_dir = stem_of(o.out) + ".runs";
  double channels = 0;
  for (const GroupLayout& g : system->layout().groups) channels += static_cast<double>(g.channels.size());
  Context ctx{o, system->layout(), runs_dir, Budget(o.budget_seconds, channels), gen, {}};
  const auto start = std::chrono::steady_clock::now();
  for (const GroupLayout& g : system->layout().groups) {
    const GroupWindows train = cut_group_windows(system->layout(), g, split.train, o.window, o.overlap);
    const GroupWindows val = cut_group_windows(system->layout(), g, split.val, o.window, o.overlap);
    if (!o.quiet)
      fmt::print("{}: {} channels from {} controls; {} train / {} validation windows of {} frames\n", face_group_name(g.group),
                 g.channels.size(), g.controls.size(), train.size(), val.size(), o.window);
    const double weight = static_cast<double>(g.channels.size());
    // Made once the first group's windows are cut, so that a training refused there leaves no
    // directory. On every rank, as every rank checks that its --out's directory exists; rank 0
    // alone writes into it.
    std::filesystem::create_directories(runs_dir);
    GroupNet& net = system->net(g.group);
    if (o.architecture.system == EditingArchitecture::ours) train_ours(ctx, dynamic_cast<GroupEditor&>(net), g, train, val, weight);
    else train_holden(ctx, dynamic_cast<HoldenNet&>(net), g, train, val, weight);
  }

  Checkpoint c = system->checkpoint();
  for (auto& [k, v] : ctx.results) c.config[k] = v;
  c.config["heldout"] = fmt::format("{}", fmt::join(o.heldout, ","));
  c.config["group"] = o.group;
  c.config["train.window"] = std::to_string(o.window);
  c.config["train.overlap"] = fmt::format("{}", o.overlap);
  c.config["train.beta"] = fmt::format("{}", o.beta);
  c.config["train.alpha"] = fmt::format("{}", o.alpha);
  c.config["train.noise"] = fmt::format("{}", o.noise);
  c.config["train.track_stacked_statistics"] = std::to_string(static_cast<int>(o.track_stacked_statistics));
  c.config["train.seed"] = std::to_string(o.seed);
  c.config["train.seconds"] = fmt::format("{:.1f}", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  c.config["train.chunks"] = std::to_string(o.chunks);
  if (ranks().is_root()) save_checkpoint(o.out, c);  // the other ranks hold the same model
  return system;
}

}  // namespace mograd
