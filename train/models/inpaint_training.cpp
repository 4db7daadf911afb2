#include "train/models/inpaint_training.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <map>
#include <tuple>
#include <utility>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/losses.h"
#include "optim/adam.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "train/data/channel_match.h"
#include "train/data/motion_energy.h"
#include "train/data/windows.h"
#include "train/face/rig.h"
#include "train/io/checkpoint_config.h"
#include "train/loop/data_parallel.h"
#include "train/loop/memory_budget.h"
#include "train/models/inpaint_inputs.h"
#include "train/models/inpaint_training_chunks.h"
#include "train/models/marginal_loss.h"
#include "train/models/masked_linear_base.h"

namespace mograd {
namespace {

constexpr const char* kModel = "inpaint";

StateDict prefixed(const StateDict& state, const std::string& prefix) {
  StateDict out;
  for (const auto& [name, t] : state) out[prefix + name] = t;
  return out;
}

NamedParameters prefixed_parameters(NamedParameters params, const std::string& prefix) {
  for (auto& [name, p] : params) name = prefix + name;
  return params;
}

StateDict unprefixed(const StateDict& state, const std::string& prefix) {
  StateDict out;
  for (const auto& [name, t] : state)
    if (name.rfind(prefix, 0) == 0) out[name.substr(prefix.size())] = t;
  return out;
}

// A checkpoint's "gen." and "disc." weights into the two networks, errors naming the file.
void load_gan_weights(InpaintGenerator& g, InpaintDiscriminator& d, const Checkpoint& c, const std::string& path) {
  try {
    g.load_state_dict(unprefixed(c.weights, "gen."));
    d.load_state_dict(unprefixed(c.weights, "disc."));
  } catch (const Error& e) {
    fail("{}: {}", path, e.what());
  }
}

// The memory the training plans for, bounded before the networks are built
// (train/loop/memory_budget.h). Measured for the activations, the critic's and the gradient
// penalty's included: 14 kB a frame of a window at 2 x BiLSTM(32) over 34 channels, 59 kB at
// BiLSTM(256); this estimate is about three times that. The critic's weights are left out
// of the parameters (a few convolutions), its activations are in the measure.
void require_training_memory(const InpaintConfig& config, const InpaintTrainOptions& options, std::int64_t windows) {
  const auto H = static_cast<double>(config.hidden), L = static_cast<double>(config.layers);
  TrainingPlan plan{.who = "[train inpaint]",
                    .network = fmt::format("{} x BiLSTM({}) over {} channels", config.layers, config.hidden,
                                           config.num_channels()),
                    .chunks = options.chunks,
                    .windows = std::min<std::int64_t>(options.batch, windows),
                    .frames = config.frames,
                    .window = fmt::format("--frames {}", config.frames)};
  plan.parameters = 8 * H * (static_cast<double>(config.generator_inputs()) + H) + (L - 1) * 8 * H * 3 * H;
  plan.bytes_per_frame = 4.0 * (80.0 * L * H + 4096.0);
  require_training_fits(plan);
}

// The rig's distances of one role over the dataset's N channels.
DistanceMap role_distances(const Dataset& ds, const char* role, std::int64_t want, const char* what) {
  if (!ds.rig) fail("[train inpaint] the dataset has no rig: {} need one", what);
  const Rig rig = Rig::from_data(*ds.rig, ds.channels);
  const std::vector<std::int64_t> idx = rig.distance_indices(role);
  if (static_cast<std::int64_t>(idx.size()) != want)
    fail("[train inpaint] {} need {} '{}' distances in the rig, it has {}", what, want, role, idx.size());
  return rig.distance_map(idx);
}

// rms of the weights / rms of their distances relative to the neutral face (the critic's
// distance inputs) over every frame of `sequences`.
double fitted_distance_scale(const std::vector<Sequence>& sequences, const DistanceMap& loss_distances) {
  double weights = 0, distances = 0, n_weights = 0, n_distances = 0;
  for (const Sequence& s : sequences) {
    const Tensor& x = s.clean;  // float32
    const Tensor d = loss_distances.relative(x);
    weights += sum_all(mul(x, x)).item();
    distances += sum_all(mul(d, d)).item();
    n_weights += static_cast<double>(x.numel());
    n_distances += static_cast<double>(d.numel());
  }
  if (!(weights > 0 && distances > 0)) return 1.0;
  return std::sqrt((weights / n_weights) / (distances / n_distances));
}

}  // namespace

InpaintIterationLosses inpaint_iteration(InpaintGenerator& g, InpaintDiscriminator& d, Adam& opt_g, Adam& opt_d,
                                         const InpaintInputs& in, const Tensor& truth, const DistanceMap& loss_distances,
                                         const InpaintLossWeights& w, Generator& gen, const GanStepCheck& step_ok) {
  const Critic critic = [&](const Var& y) { return d.forward(y); };
  Var fill;
  {
    NoGradGuard no_grad;  // the D step does not train G
    fill = inpaint_fill(g, in);
  }
  InpaintIterationLosses l;
  l.d = discriminator_loss(critic, fill, truth, in.mask, loss_distances, w, gen, in.valid);
  opt_d.zero_grad();
  backward(l.d.total);
  if (step_ok && !step_ok(GanStep::discriminator,
                          {{"L_D", l.d.total.value().item()}, {"real", l.d.real}, {"fake", l.d.fake}, {"gp", l.d.gp}})) {
    l.skipped = true;
    return l;
  }
  opt_d.step();

  l.g = generator_step_loss(g, critic, in, truth, loss_distances, w, gen);
  opt_g.zero_grad();
  backward(l.g.total);
  if (step_ok && !step_ok(GanStep::generator,
                          {{"L_G", l.g.total.value().item()}, {"adv", l.g.adversarial}, {"feat", l.g.feat}, {"dis", l.g.dis}})) {
    l.skipped = true;
    return l;
  }
  opt_g.step();
  return l;
}

InpaintNetworks load_inpaint_networks(const std::string& path, Generator& gen) {
  const Checkpoint c = load_checkpoint(path, kModel);
  InpaintNetworks n;
  n.config = InpaintConfig::read_from(c.config, path);
  const auto value = [&](const char* key) { return config_value(c.config, key, path); };
  try {
    n.loss.form = parse_adversarial_form(value("inpaint.loss"));
  } catch (const Error& e) {
    fail("{}: config 'inpaint.loss': {}", path, e.what());
  }
  const std::string alpha_on = value("inpaint.alpha_on");
  if (alpha_on != "erased" && alpha_on != "kept")
    fail("{}: config 'inpaint.alpha_on' is '{}', expected erased or kept", path, alpha_on);
  n.loss.alpha_on_kept = alpha_on == "kept";
  if (const auto feat = c.config.find("inpaint.feat_loss"); feat != c.config.end()) {  // absent before the option
    if (feat->second != "absolute" && feat->second != "squared")
      fail("{}: config 'inpaint.feat_loss' is '{}', expected absolute or squared", path, feat->second);
    n.loss.feat_squared = feat->second == "squared";
  }
  if (c.config.count("inpaint.variety"))  // absent before the option: one fill
    n.loss.variety = static_cast<int>(config_int(c.config, "inpaint.variety", path, 1, 64));
  for (auto [key, w] : {std::pair{"inpaint.alpha_gt", &n.loss.alpha_gt}, std::pair{"inpaint.w_adv", &n.loss.adversarial},
                        std::pair{"inpaint.w_feat", &n.loss.feat},
                        std::pair{"inpaint.w_dis", &n.loss.dis}, std::pair{"inpaint.w_gp", &n.loss.gp}}) {
    *w = config_real(c.config, key, path, 0.0, std::numeric_limits<double>::infinity(), "a weight >= 0");
  }
  if (c.config.count("inpaint.w_marg"))  // absent before the option: no L_marg
    n.loss.marginal = config_real(c.config, "inpaint.w_marg", path, 0.0, std::numeric_limits<double>::infinity(), "a weight >= 0");
  try {
    std::tie(n.gen, n.disc) = build_under_budget(
        c,
        fmt::format("config declares a GAN of {} x BiLSTM({}) and a critic of {} channels", n.config.layers,
                    n.config.hidden, fmt::join(n.config.critic_channels, ", ")),
        [&] {
          return std::pair{std::make_shared<InpaintGenerator>(n.config, gen),
                           std::make_shared<InpaintDiscriminator>(n.config, gen)};
        });
  } catch (const Error& e) {
    fail("{}: {}", path, e.what());
  }
  load_gan_weights(*n.gen, *n.disc, c, path);
  n.gen->eval();
  n.disc->eval();
  return n;
}

double default_marginal_weight(InpaintGuide guide) { return guide == InpaintGuide::controls ? 0.0 : 0.1; }

const char* validation_error_name(const InpaintLossWeights& w) { return w.feat_squared ? "MSE" : "L1"; }

Sequence at_inpaint_rate(const Sequence& s) { return std::abs(s.fps - kInpaintFps) < 1e-9 ? s : resample(s, kInpaintFps); }

std::vector<Sequence> split_sequences(const Dataset& ds, const std::string& split, const std::string& group) {
  std::vector<Sequence> out;
  for (const Sequence& s : ds.sequences)
    if ((split.empty() || s.split == split) && (group.empty() || s.group == group)) out.push_back(s);
  return out;
}

std::vector<Sequence> inpaint_sequences(const Dataset& ds, const std::string& split, const std::string& group) {
  std::vector<Sequence> out = split_sequences(ds, split, group);
  for (Sequence& s : out) s = at_inpaint_rate(s);
  return out;
}

namespace {

// The options a training cannot start with, refused before the data is read.
void require_trainable(const Dataset& ds, const InpaintConfig& config, const InpaintTrainOptions& options) {
  if (config.channels != ds.channels) fail("[train inpaint] the model's channels are not the dataset's");
  if (options.chunks < 0) fail("[train inpaint] --chunks must be at least 1, got {}", options.chunks);
  if (options.chunks > 0 || ranks().size() > 1) require_chunks_for_ranks(options.chunks);
}

// The train and val sequences at 25 fps and their windows; an empty split, or batches that
// would not fit in memory, are refused.
struct InpaintSplits {
  std::vector<Sequence> train, val;
  std::vector<Window> windows, val_windows;
};

InpaintSplits inpaint_splits(const Dataset& ds, const InpaintConfig& config, const InpaintTrainOptions& options) {
  InpaintSplits s;
  s.train = inpaint_sequences(ds, "train", options.group);
  s.val = inpaint_sequences(ds, "val", options.group);
  // Takes shorter than a window are padded (make_padded_windows; inpaint_inputs.h says why).
  s.val_windows = make_padded_windows(s.val, config.frames, 0.0);
  s.windows = make_padded_windows(s.train, config.frames, options.overlap);
  if (s.windows.empty() || s.val_windows.empty())
    fail("[train inpaint] no sequences in the {} split{}", s.windows.empty() ? "train" : "val",
         options.group.empty() ? "" : fmt::format(" of group '{}'", options.group));
  require_training_memory(config, options, static_cast<std::int64_t>(s.windows.size()));
  return s;
}

// The checkpoint's config: the model's and the options that trained it.
std::map<std::string, std::string> saved_config(const InpaintConfig& config, const InpaintTrainOptions& options) {
  std::map<std::string, std::string> saved{{"inpaint.group", options.group},
                                           {"inpaint.overlap", fmt::format("{}", options.overlap)},
                                           {"inpaint.lr", fmt::format("{}", options.lr)},
                                           {"inpaint.loss", adversarial_form_name(options.loss.form)},
                                           {"inpaint.alpha_gt", fmt::format("{}", options.loss.alpha_gt)},
                                           {"inpaint.alpha_on", options.loss.alpha_on_kept ? "kept" : "erased"},
                                           {"inpaint.feat_loss", options.loss.feat_squared ? "squared" : "absolute"},
                                           {"inpaint.variety", std::to_string(options.loss.variety)},
                                           {"inpaint.select", inpaint_selection_name(options.select)},
                                           {"inpaint.w_adv", fmt::format("{}", options.loss.adversarial)},
                                           {"inpaint.w_feat", fmt::format("{}", options.loss.feat)},
                                           {"inpaint.w_dis", fmt::format("{}", options.loss.dis)},
                                           {"inpaint.w_gp", fmt::format("{}", options.loss.gp)},
                                           {"inpaint.w_marg", fmt::format("{}", options.loss.marginal)}};
  config.write_to(saved);
  if (options.chunks > 0) saved["inpaint.chunks"] = std::to_string(options.chunks);
  return saved;
}

// The two networks and their optimizers, as a checkpoint holds them ("gen.", "disc.").
struct Gan {
  InpaintGenerator g;
  InpaintDiscriminator d;
  Adam opt_g, opt_d;

  Gan(const InpaintConfig& config, double lr, Generator& gen)
      : g(config, gen), d(config, gen), opt_g(g.named_parameters(), AdamOptions{.lr = lr}),
        opt_d(d.named_parameters(), AdamOptions{.lr = lr}) {}

  // Checked before the first step: the channels as eval pairs them, weights, both optimizers.
  void resume(const Checkpoint& c, const Dataset& ds, const TrainingRunOptions& run, Generator& gen) {
    const std::string last = TrainingRun::last_path(run.out);
    require_same_channels(InpaintConfig::read_from(c.config, last).channels, last, ds.channels, run.data);
    load_gan_weights(g, d, c, last);
    load_optimizer_state(opt_g, unprefixed(c.optimizer, "gen."), last, "gen.");
    load_optimizer_state(opt_d, unprefixed(c.optimizer, "disc."), last, "disc.");
    require_step_of(c, opt_g, last);
    if (!c.rng) fail("{}: no generator state to resume from", last);
    gen.set_state(*c.rng);
  }

  Checkpoint snapshot(const std::map<std::string, std::string>& config, const Generator& gen) const {
    Checkpoint s;
    s.config = config;
    s.weights = prefixed(g.state_dict(), "gen.");
    s.weights.merge(prefixed(d.state_dict(), "disc."));
    s.optimizer = prefixed(opt_g.state_dict(), "gen.");
    s.optimizer.merge(prefixed(opt_d.state_dict(), "disc."));
    s.step = opt_g.steps();
    s.rng = gen.state();
    return s;
  }
};

// An epoch's losses, summed over the batches that trained both networks.
class EpochLosses {
 public:
  // Adds a batch's terms; returns its L_G, the progress line's loss.
  double add(const InpaintIterationLosses& l) {
    const double total_g = l.g.total.value().item();
    const double terms[8] = {total_g, l.g.adversarial, l.g.feat, l.g.dis, l.g.marginal, l.d.total.value().item(),
                             l.d.real + l.d.fake, l.d.gp};
    for (int k = 0; k < 8; ++k) sums_[k] += terms[k];
    nb_ += 1;
    return total_g;
  }

  Metrics means() const {
    return {{"loss_g", sums_[0] / nb_}, {"adv_g", sums_[1] / nb_}, {"feat", sums_[2] / nb_}, {"dis", sums_[3] / nb_},
            {"marg", sums_[4] / nb_}, {"loss_d", sums_[5] / nb_}, {"adv_d", sums_[6] / nb_}, {"gp", sums_[7] / nb_}};
  }

 private:
  double sums_[8] = {};  // L_G, adversarial, feat, dis, marg, L_D, real + fake, gp
  double nb_ = 0;
};

// The epochs' batches: each one's frame mask and guidance drawn, then the D and G steps, on
// the whole batch or in --chunks.
class GanEpochs {
 public:
  GanEpochs(Gan& gan, TrainingRun& run, const InpaintConfig& config, const InpaintTrainOptions& options,
            const std::vector<Sequence>& train, const DistanceMap& loss_distances, const DistanceMap& controls)
      : gan_(gan), run_(run), config_(config), options_(options), train_(train), loss_distances_(loss_distances),
        controls_(controls),
        chunked_(options.chunks > 0 ? std::make_unique<InpaintChunkedIteration>(gan.g, gan.d, config, options.chunks)
                                    : nullptr),
        g_params_(prefixed_parameters(gan.g.named_parameters(), "gen.")),
        d_params_(prefixed_parameters(gan.d.named_parameters(), "disc.")) {}

  EpochLosses epoch(const std::vector<Window>& windows, Generator& gen) {
    // Each epoch shuffles the windows' own order, not the last epoch's: an epoch's order then
    // depends on the generator alone, which the checkpoint holds, so a resume continues the
    // uninterrupted run bit for bit.
    std::vector<Window> order = windows;
    shuffle_windows(order, gen);
    const std::vector<std::span<const Window>> batches = epoch_batches(order);
    EpochLosses losses;
    for (std::size_t i = 0; i < batches.size(); ++i) {
      const Batch b = make_batch(train_, batches[i], config_.frames);
      const Tensor mask = random_frame_mask(b, gen);
      const InpaintInputs in = make_inpaint_inputs(config_.guide, b, mask, controls_, kInpaintFps, gen);
      const auto batch = static_cast<std::int64_t>(i + 1);
      const InpaintIterationLosses l = step(batch, in, b.clean, gen);
      const double total_g = l.skipped ? NAN : losses.add(l);
      if (!run_.batch_done(batch, static_cast<std::int64_t>(batches.size()), b.clean.shape()[0] * config_.frames, total_g))
        break;
    }
    return losses;
  }

 private:
  // The windows cut into batches of --batch, at most --batches-per-epoch of them.
  std::vector<std::span<const Window>> epoch_batches(const std::vector<Window>& order) const {
    std::vector<std::span<const Window>> batches = batch_ranges(order, static_cast<std::size_t>(options_.batch));
    if (options_.max_batches_per_epoch > 0 && batches.size() > static_cast<std::size_t>(options_.max_batches_per_epoch))
      batches.resize(options_.max_batches_per_epoch);
    return batches;
  }

  // The D and G steps on one batch; the run's non-finite guard checks each before its optimizer step.
  InpaintIterationLosses step(std::int64_t batch, const InpaintInputs& in, const Tensor& truth, Generator& gen) {
    const GanStepCheck step_ok = [&](GanStep step, const Metrics& terms) {
      const bool d_step = step == GanStep::discriminator;
      return run_.step_ok(batch, terms, d_step ? d_params_ : g_params_, d_step ? "D step" : "G step");
    };
    return chunked_ ? chunked_->run(gan_.opt_g, gan_.opt_d, in, truth, loss_distances_, options_.loss, gen, step_ok)
                    : inpaint_iteration(gan_.g, gan_.d, gan_.opt_g, gan_.opt_d, in, truth, loss_distances_, options_.loss,
                                        gen, step_ok);
  }

  Gan& gan_;
  TrainingRun& run_;
  const InpaintConfig& config_;
  const InpaintTrainOptions& options_;
  const std::vector<Sequence>& train_;
  const DistanceMap& loss_distances_;
  const DistanceMap& controls_;
  std::unique_ptr<InpaintChunkedIteration> chunked_;
  const NamedParameters g_params_, d_params_;  // the checkpoint's names, for the non-finite guard's messages
};

}  // namespace

InpaintTrainResult train_inpaint(const Dataset& ds, const InpaintConfig& given, const InpaintTrainOptions& options) {
  require_trainable(ds, given, options);
  const InpaintSplits data = inpaint_splits(ds, given, options);
  InpaintConfig config = given;
  const DistanceMap loss_distances = role_distances(ds, kRoleLoss, config.distances, "the loss distances");
  if (options.fit_distance_scale) config.distance_scale = fitted_distance_scale(data.train, loss_distances);
  const DistanceMap controls = config.guide == InpaintGuide::controls
                                   ? role_distances(ds, kRoleControl, 8, "controls guidance")
                                   : DistanceMap();

  Generator gen(options.seed);
  Gan gan(config, options.lr, gen);
  TrainingRun run(kModel, options.run);
  if (const auto& c = run.resumed()) gan.resume(*c, ds, options.run, gen);
  GanEpochs epochs(gan, run, config, options, data.train, loss_distances, controls);
  const Rig rig = Rig::from_data(*ds.rig, ds.channels);  // role_distances refused a dataset without one
  const DistanceMap closures = closure_distances(rig);
  const InpaintValidationSet val{data.val,    data.val_windows, config.frames, options.seed + 1, config.guide,
                                 loss_distances, controls,      closures,      options.loss.feat_squared};
  run.progress().line(fmt::format("{} training windows, {} validation windows of {} frames, {} guidance, {} loss",
                                  data.windows.size(), data.val_windows.size(), config.frames,
                                  inpaint_guide_name(config.guide), adversarial_form_name(options.loss.form)));
  if (options.select == InpaintSelection::lifelike && closures.num_distances() == 0)
    fail("[train inpaint] --select lifelike counts closures on the rig's eyelid_gap_right, eyelid_gap_left and "
         "lip_gap_mid distances, and the dataset's rig lacks one of them");
  const InpaintValidation linear = validate_linear_fills(val);
  run.set_val_reference("linear interpolation", selection_score(options.select, linear, linear));
  const std::map<std::string, std::string> saved = saved_config(config, options);
  InpaintValidation best;  // of the best epoch of this run (a resumed run's earlier best is not re-measured)
  while (run.next_epoch()) {
    const EpochLosses losses = epochs.epoch(data.windows, gen);
    const InpaintValidation v = validate_fills(gan.g, val);
    Metrics metrics = losses.means();
    metrics.emplace_back("val_error", v.error);
    metrics.emplace_back("val_velocity", v.velocity_log_error);
    metrics.emplace_back("val_marginal", v.marginal);
    metrics.emplace_back("val_blinks", v.blink_ratio());
    metrics.emplace_back("val_lips", v.lip_closure_ratio());
    if (run.epoch_done(metrics, selection_score(options.select, v, linear), gan.snapshot(saved, gen))) best = v;
  }
  return {run.best_val(), best, linear, run.best_epoch(), run.epoch(), run.seconds()};
}

}  // namespace mograd
