#include "train/models/inpaint_gan.h"

#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "autograd/ops.h"
#include "tensor/error.h"
#include "train/face/visemes.h"
#include "train/io/checkpoint_config.h"
#include "train/io/named_choice.h"
#include "train/models/masked_linear_base.h"

namespace mograd {
namespace {

constexpr const char* kGuideNames[] = {"none", "keyframes", "noisy", "visemes", "controls"};
constexpr const char* kFillNames[] = {"whole", "over-linear", "linear-residual"};
constexpr std::int64_t kControlDistances = 8;
const Conv1dGeometry kCriticGeometry{.stride = 2, .padding = 1, .dilation = 1};
constexpr std::int64_t kCriticKernel = 3;

}  // namespace

void InpaintConfig::write_to(std::map<std::string, std::string>& config) const {
  config["inpaint.channels"] = fmt::format("{}", fmt::join(channels, ","));
  config["inpaint.guide"] = inpaint_guide_name(guide);
  config["inpaint.frames"] = std::to_string(frames);
  config["inpaint.layers"] = std::to_string(layers);
  config["inpaint.hidden"] = std::to_string(hidden);
  config["inpaint.cell"] = recurrent_cell_name(cell);
  config["inpaint.fill"] = inpaint_fill_name(fill);
  config["inpaint.dropout"] = fmt::format("{}", dropout);
  config["inpaint.distances"] = std::to_string(distances);
  config["inpaint.critic_channels"] = fmt::format("{}", fmt::join(critic_channels, ","));
  config["inpaint.leaky_slope"] = fmt::format("{}", leaky_slope);
  config["inpaint.distance_scale"] = fmt::format("{}", distance_scale);
}

InpaintConfig InpaintConfig::read_from(const std::map<std::string, std::string>& config, const std::string& path) {
  InpaintConfig c;
  c.channels = config_names(config, "inpaint.channels", path);
  try {
    c.guide = parse_inpaint_guide(config_value(config, "inpaint.guide", path));
  } catch (const Error& e) {
    fail("{}: config 'inpaint.guide': {}", path, e.what());
  }
  c.frames = config_int(config, "inpaint.frames", path, 16, 1 << 24);
  c.layers = config_int(config, "inpaint.layers", path, 1, 64);
  c.hidden = config_int(config, "inpaint.hidden", path, 1, 1 << 16);
  if (const auto cell = config.find("inpaint.cell"); cell != config.end()) try {
      c.cell = parse_recurrent_cell(cell->second);
    } catch (const Error& e) {
      fail("{}: config 'inpaint.cell': {}", path, e.what());
    }
  if (const auto fill = config.find("inpaint.fill"); fill != config.end()) try {
      c.fill = parse_inpaint_fill(fill->second);
    } catch (const Error& e) {
      fail("{}: config 'inpaint.fill': {}", path, e.what());
    }
  c.dropout = config_real(config, "inpaint.dropout", path, 0.0, 1.0, "a probability in [0, 1)");
  c.distances = config_int(config, "inpaint.distances", path, 0, 1 << 16);
  const std::vector<std::string> critic =
      config_list(config, "inpaint.critic_channels", path);
  if (critic.size() != c.critic_channels.size())
    fail("{}: config 'inpaint.critic_channels' is '{}', expected {} channel counts", path,
         config_value(config, "inpaint.critic_channels", path), c.critic_channels.size());
  for (std::size_t i = 0; i < critic.size(); ++i)
    c.critic_channels[i] = parse_config_int(critic[i], "inpaint.critic_channels", path, 1, 1 << 16);
  c.leaky_slope = config_real(config, "inpaint.leaky_slope", path, 0.0, 1.0, "a slope in [0, 1)");
  c.distance_scale = config_real(config, "inpaint.distance_scale", path, 1e-12, 1e12, "a scale > 0");
  return c;
}

const char* inpaint_guide_name(InpaintGuide g) { return kGuideNames[static_cast<int>(g)]; }

InpaintGuide parse_inpaint_guide(const std::string& name) {
  return choice_from_name<InpaintGuide>(name, kGuideNames, "inpaint", "guidance");
}

const char* inpaint_fill_name(InpaintFill f) { return kFillNames[static_cast<int>(f)]; }

InpaintFill parse_inpaint_fill(const std::string& name) {
  return choice_from_name<InpaintFill>(name, kFillNames, "inpaint", "fill");
}

std::int64_t InpaintConfig::guide_features() const {
  switch (guide) {
    case InpaintGuide::none: return 0;
    case InpaintGuide::keyframes: return num_channels() + 1;
    case InpaintGuide::noisy: return num_channels();
    case InpaintGuide::visemes: return kNumVisemes;
    case InpaintGuide::controls: return kControlDistances;
  }
  return 0;
}

std::int64_t InpaintConfig::critic_frames() const {
  std::int64_t t = frames;
  for (std::size_t i = 0; i < critic_channels.size(); ++i) t = conv1d_output_length(t, kCriticKernel, kCriticGeometry);
  return t;
}

InpaintGenerator::InpaintGenerator(const InpaintConfig& config, Generator& gen) : config_(config) {
  if (config_.channels.empty()) fail("[inpaint] no channels");
  if (config_.layers < 1 || config_.hidden < 1)
    fail("[inpaint] layers and hidden must be positive, got {} and {}", config_.layers, config_.hidden);
  // Fused cells: the generator is only ever differentiated once (the penalty's second order
  // runs through the discriminator, on a detached fill).
  const RecurrentOptions options{.num_layers = config_.layers, .dropout = config_.dropout, .dtype = config_.dtype,
                                 .dropout_generator = &gen};
  const std::int64_t in = config_.generator_inputs(), H = config_.hidden;
  // The module keeps its cell's name, so an LSTM generator's weights read "lstm.0.w_ih" as before.
  if (config_.cell == RecurrentCellKind::gru)
    recurrent_ = register_module("gru", std::make_shared<BiGRU>(in, H, gen, options));
  else
    recurrent_ = register_module("lstm", std::make_shared<BiLSTM>(in, H, gen, options));
  out_ = register_module("out", std::make_shared<Linear>(2 * H, config_.num_channels(), gen,
                                                         LinearOptions{.dtype = config_.dtype}));
}

std::string InpaintGenerator::describe() const {
  return fmt::format("InpaintGenerator({} guidance, {} inputs -> {} channels, {}, {} fill)", inpaint_guide_name(config_.guide),
                     config_.generator_inputs(), config_.num_channels(), recurrent_cell_name(config_.cell),
                     inpaint_fill_name(config_.fill));
}

Var InpaintGenerator::forward(const Var& masked, const Var& mask, const Var& noise, const Var& constraint) {
  const std::int64_t N = config_.num_channels(), F = config_.guide_features();
  if (masked.rank() != 3 || masked.shape()[2] != N)
    fail("[inpaint generator] expected the masked animation [B, T, {}], got {}", N, masked.shape().str());
  const Shape frame{masked.shape()[0], masked.shape()[1], 1};
  if (!(mask.shape() == frame) || !(noise.shape() == frame))
    fail("[inpaint generator] expected mask and noise {}, got {} and {}", frame.str(), mask.shape().str(),
         noise.shape().str());
  const Var line = config_.fill == InpaintFill::whole ? Var() : Var(masked_linear_base(masked.value(), mask.value()));
  std::vector<Var> parts{config_.fill == InpaintFill::linear_residual ? line : masked, mask, noise};
  if (F > 0) {
    const Shape want{frame[0], frame[1], F};
    if (!constraint.defined() || !(constraint.shape() == want))
      fail("[inpaint generator] {} guidance expects a constraint {}, got {}", inpaint_guide_name(config_.guide),
           want.str(), constraint.defined() ? constraint.shape().str() : "none");
    parts.push_back(constraint);
  }
  const Var out = out_->forward(recurrent_->forward(concat(parts, 2)));
  return config_.fill == InpaintFill::whole ? out : add(line, out);
}

InpaintDiscriminator::InpaintDiscriminator(const InpaintConfig& config, Generator& gen) : config_(config) {
  if (config_.critic_frames() < 1) fail("[inpaint discriminator] {} frames are too few", config_.frames);
  std::int64_t in = config_.critic_inputs();
  for (std::size_t i = 0; i < config_.critic_channels.size(); ++i) {
    const std::int64_t out = config_.critic_channels[i];
    auto conv = std::make_shared<Conv1D>(in, out, kCriticKernel, gen,
                                         Conv1DOptions{.stride = kCriticGeometry.stride,
                                                       .padding = kCriticGeometry.padding,
                                                       .dtype = config_.dtype});
    convs_.push_back(register_module(fmt::format("conv{}", i), std::make_shared<SpectralNorm>(conv, gen)));
    in = out;
  }
  if (!(config_.distance_scale > 0 && std::isfinite(config_.distance_scale)))
    fail("[inpaint discriminator] distance_scale must be positive, got {}", config_.distance_scale);
  std::vector<double> scale(static_cast<std::size_t>(config_.critic_inputs()), 1.0);
  for (std::int64_t k = config_.num_channels(); k < config_.critic_inputs(); ++k) scale[k] = config_.distance_scale;
  column_scale_ = Tensor::from(scale, {1, 1, config_.critic_inputs()}, config_.dtype);
  score_ = register_module("score", std::make_shared<Linear>(config_.critic_frames() * in, 1, gen,
                                                             LinearOptions{.dtype = config_.dtype}));
}

std::string InpaintDiscriminator::describe() const {
  return fmt::format("InpaintDiscriminator([{}, {}] -> 1)", config_.frames, config_.critic_inputs());
}

Var InpaintDiscriminator::forward(const Var& y) {
  if (y.rank() != 3 || y.shape()[1] != config_.frames || y.shape()[2] != config_.critic_inputs())
    fail("[inpaint discriminator] expected Y [B, {}, {}], got {}", config_.frames, config_.critic_inputs(),
         y.shape().str());
  Var h = config_.distance_scale == 1.0 ? y : y * expand(Var(column_scale_), y.shape());
  for (auto& conv : convs_) h = leaky_relu(conv->forward(h), config_.leaky_slope);
  return score_->forward(reshape(h, {y.shape()[0], -1}));
}

Var critic_input(const Var& animation, const DistanceMap& loss_distances) {
  return concat({animation, loss_distances.relative(animation)}, 2);
}

}  // namespace mograd
