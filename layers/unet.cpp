#include "layers/unet.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "autograd/ops.h"

namespace mograd {

ConvBlock::ConvBlock(std::int64_t in, std::int64_t out, Generator& gen, std::int64_t kernel, double elu_alpha, Dtype dtype) {
  if (kernel < 1 || kernel % 2 == 0) fail("[ConvBlock] the kernel must be odd to keep the length, got {}", kernel);
  norm_ = register_module("norm", std::make_shared<BatchNorm1D>(in, BatchNormOptions{.dtype = dtype}));
  conv_ = register_module("conv", std::make_shared<Conv1D>(in, out, kernel, gen, Conv1DOptions{.padding = kernel / 2, .dtype = dtype}));
  act_ = register_module("act", std::make_shared<ELU>(elu_alpha));
}

std::string ConvBlock::describe() const {
  return fmt::format("ConvBlock({} -> {}: BatchNorm1D, Conv1D kernel {}, ELU)", conv_->in_channels(), conv_->out_channels(),
                     conv_->kernel_size());
}

Var ConvBlock::forward(const Var& x) {
  // The convolution and the ELU as one node (the activation in the convolution's epilogue)
  // where the fused node's backward applies: it reads the sign from the output (alpha > 0).
  Var h = norm_->forward(x);
  return act_->alpha() > 0 ? conv_->forward_elu(h, act_->alpha()) : act_->forward(conv_->forward(h));
}

std::shared_ptr<Sequential> UNet1D::make_blocks(std::int64_t in, std::int64_t out, Generator& gen) {
  auto blocks = std::make_shared<Sequential>();
  for (int b = 0; b < options_.blocks_per_level; ++b)
    blocks->emplace<ConvBlock>(b == 0 ? in : out, out, gen, options_.kernel, options_.elu_alpha, options_.dtype);
  return blocks;
}

double unet_parameter_count(std::int64_t in, std::int64_t out, const UNetOptions& options) {
  const double k = static_cast<double>(options.kernel);
  // A block: BatchNorm's scale and shift of its input, the convolution's kernel and bias.
  const auto blocks = [&](double from, double to) {
    const double first = 2 * from + k * from * to + to, rest = 2 * to + k * to * to + to;
    return first + (options.blocks_per_level - 1) * rest;
  };
  const auto& w = options.widths;
  if (w.empty()) return 0;  // UNet1D refuses it, naming the problem
  const auto width = [&](std::size_t l) { return static_cast<double>(w[l]); };
  const std::size_t D = w.size() - 1;
  double n = blocks(D == 0 ? static_cast<double>(in) : width(D - 1), width(D));
  for (std::size_t l = 0; l < D; ++l)
    n += blocks(l == 0 ? static_cast<double>(in) : width(l - 1), width(l)) + blocks(width(l) + width(l + 1), width(l));
  return n + k * width(0) * static_cast<double>(out) + static_cast<double>(out);
}

UNet1D::UNet1D(std::int64_t in, std::int64_t out, Generator& gen, UNetOptions o) : in_(in), out_(out), options_(std::move(o)) {
  const auto& w = options_.widths;
  if (in < 1 || out < 1) fail("[UNet1D] channel counts must be positive, got {} -> {}", in, out);
  if (w.empty()) fail("[UNet1D] needs at least one width");
  for (std::int64_t c : w)
    if (c < 1) fail("[UNet1D] widths must be positive, got {}", fmt::join(w, ", "));
  if (options_.blocks_per_level < 1) fail("[UNet1D] blocks_per_level must be >= 1, got {}", options_.blocks_per_level);
  if (options_.kernel < 1 || options_.kernel % 2 == 0) fail("[UNet1D] the kernel must be odd, got {}", options_.kernel);
  const int D = depth();
  if (D > 30) fail("[UNet1D] depth {} is too large", D);

  // Built (and so initialised from `gen`) in the order data flows through them.
  auto down = register_module("down", std::make_shared<ModuleList>());
  for (int l = 0; l < D; ++l) down_levels_.push_back(down->add(make_blocks(l == 0 ? in : w[l - 1], w[l], gen)));
  bottom_ = register_module("bottom", make_blocks(D == 0 ? in : w[D - 1], w[D], gen));
  up_levels_.resize(static_cast<std::size_t>(D));
  for (int l = D - 1; l >= 0; --l) up_levels_[l] = make_blocks(w[l] + w[l + 1], w[l], gen);
  auto up = register_module("up", std::make_shared<ModuleList>());
  for (int l = 0; l < D; ++l) up->add(up_levels_[l]);
  head_ = register_module("head", std::make_shared<Conv1D>(w[0], out, options_.kernel, gen,
                                                           Conv1DOptions{.padding = options_.kernel / 2, .dtype = options_.dtype}));
  pool_ = std::make_shared<MaxPool1D>(2);
  upsample_ = std::make_shared<Upsample1D>(2, options_.upsample);
}

UNetFeatures UNet1D::encode(const Var& x) {
  if (x.rank() != 3 || x.shape()[2] != in_) fail("[UNet1D] expected input [B, T, {}], got {}", in_, x.shape().str());
  const std::int64_t T = x.shape()[1];
  if (T < 1 || T % length_multiple() != 0)
    fail("[UNet1D] the sequence length must be a positive multiple of 2^depth = {} (depth {}), got T = {} in {}",
         length_multiple(), depth(), T, x.shape().str());
  UNetFeatures f;
  Var h = x;
  for (auto& level : down_levels_) {
    h = level->forward(h);
    f.skips.push_back(h);
    h = pool_->forward(h);
  }
  f.bottom = bottom_->forward(h);
  return f;
}

Var UNet1D::decode(const UNetFeatures& f) {
  if (f.skips.size() != static_cast<std::size_t>(depth()))
    fail("[UNet1D] decode expects {} skip features, got {}", depth(), f.skips.size());
  Var h = f.bottom;
  for (int l = depth() - 1; l >= 0; --l) {
    h = concat({f.skips[l], upsample_->forward(h)}, 2);
    h = up_levels_[l]->forward(h);
  }
  return head_->forward(h);
}

Var UNet1D::forward(const Var& x) { return decode(encode(x)); }

std::string UNet1D::describe() const {
  return fmt::format("UNet1D({} -> {}, widths {{{}}}, {} block{} per level, {} upsampling)", in_, out_, fmt::join(options_.widths, ", "),
                     options_.blocks_per_level, options_.blocks_per_level == 1 ? "" : "s",
                     options_.upsample == UpsampleMode::nearest ? "nearest" : "linear");
}

}  // namespace mograd
