#pragma once
// UNet1D: the fully convolutional regressor (and autoencoder) of thesis ch. 5, over
// sequences [B, T, Cin] -> [B, T, Cout] (window T = 64 frames there).
//
// Every convolutional block is BatchNorm1D -> Conv1D (kernel 3, padding 1, so lengths are
// kept) -> ELU. With widths {w0, ..., wD} (depth D = widths.size() − 1):
//
//   encoder, level l < D:  blocks to w_l            -> skip_l,  then MaxPool1D(2)
//   bottom:                blocks to w_D
//   decoder, level l = D−1 .. 0:
//                          Upsample1D(2), concat [skip_l, upsampled] on the channel axis
//                          (w_l + w_{l+1} channels), blocks to w_l
//   head:                  Conv1D(w0 -> Cout, kernel 3, padding 1), no activation
//
// "blocks" is `blocks_per_level` ConvBlocks (the first changes the width, the rest keep it).
// The thesis does not give the block count per level; 2 is Ronneberger et al.'s U-Net.
// T must be divisible by 2^D so that every pooled length upsamples back exactly.
// Parameter names: down.<l>.<block>.{norm,conv}.*, bottom.<block>.*, up.<l>.<block>.*, head.*
#include <memory>
#include <vector>

#include "layers/activations.h"
#include "layers/batch_norm.h"
#include "layers/conv.h"
#include "layers/pooling.h"
#include "layers/sequential.h"

namespace mograd {

// BatchNorm1D -> Conv1D(kernel, padding kernel / 2) -> ELU.
class ConvBlock : public UnaryModule {
 public:
  ConvBlock(std::int64_t in_channels, std::int64_t out_channels, Generator& gen, std::int64_t kernel = 3, double elu_alpha = 1.0,
            Dtype dtype = Dtype::f32);
  Var forward(const Var& x) override;
  std::string describe() const override;
  BatchNorm1D& norm() { return *norm_; }
  Conv1D& conv() { return *conv_; }

 private:
  std::shared_ptr<BatchNorm1D> norm_;
  std::shared_ptr<Conv1D> conv_;
  std::shared_ptr<ELU> act_;
};

struct UNetOptions {
  std::vector<std::int64_t> widths = {64, 128, 256};
  int blocks_per_level = 2;
  std::int64_t kernel = 3;  // odd, so that padding kernel / 2 keeps the length
  UpsampleMode upsample = UpsampleMode::nearest;
  double elu_alpha = 1.0;
  Dtype dtype = Dtype::f32;
};

// What the encoder hands the decoder: the skip features of each level and the bottom.
struct UNetFeatures {
  std::vector<Var> skips;  // skips[l]: [B, T / 2^l, w_l]
  Var bottom;              // [B, T / 2^D, w_D]
};

// The number of parameters UNet1D(in, out, ·, options) has, without building it: for bounds
// on what a training of it allocates (a double: widths a user asks for may not fit int64).
double unet_parameter_count(std::int64_t in, std::int64_t out, const UNetOptions& options);

class UNet1D : public UnaryModule {
 public:
  UNet1D(std::int64_t in_channels, std::int64_t out_channels, Generator& gen, UNetOptions options = {});
  Var forward(const Var& x) override;  // decode(encode(x))
  std::string describe() const override;

  UNetFeatures encode(const Var& x);
  Var decode(const UNetFeatures& features);

  int depth() const { return static_cast<int>(options_.widths.size()) - 1; }
  // Input lengths must be multiples of this (2^depth).
  std::int64_t length_multiple() const { return std::int64_t{1} << depth(); }
  std::int64_t in_channels() const { return in_; }
  std::int64_t out_channels() const { return out_; }
  const UNetOptions& options() const { return options_; }

 private:
  std::shared_ptr<Sequential> make_blocks(std::int64_t in, std::int64_t out, Generator& gen);

  std::int64_t in_, out_;
  UNetOptions options_;
  // One Sequential of blocks per level; up_levels_[l] decodes level l (registered as up.<l>).
  std::vector<std::shared_ptr<Sequential>> down_levels_, up_levels_;
  std::shared_ptr<Sequential> bottom_;
  std::shared_ptr<MaxPool1D> pool_;
  std::shared_ptr<Upsample1D> upsample_;
  std::shared_ptr<Conv1D> head_;
};

}  // namespace mograd
