// UNet1D: shapes and names, the length check, skip connections that carry gradient, the
// parameters' gradients against finite differences, and the ch. 5 freezing pattern.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"
#include "layers/unet.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

constexpr Dtype f64 = Dtype::f64;

double norm_of(const Var& g) {
  if (!g.defined()) return 0.0;
  double s = 0;
  for (double v : g.value().to_vector()) s += v * v;
  return std::sqrt(s);
}

TEST(UNet1D, ThesisShapeMapsAWindowToTheSameLength) {
  Generator g(1);
  UNet1D net(8, 29, g);  // widths {64, 128, 256}: depth 2
  EXPECT_EQ(net.depth(), 2);
  EXPECT_EQ(net.length_multiple(), 4);
  Var y = net(Var(rand_normal({2, 64, 8}, 0, 1, g)));
  EXPECT_EQ(y.shape(), (Shape{2, 64, 29}));
  EXPECT_EQ(y.dtype(), Dtype::f32);
  EXPECT_TRUE(all_finite(y.value()));
  EXPECT_EQ(net.describe(), "UNet1D(8 -> 29, widths {64, 128, 256}, 2 blocks per level, nearest upsampling)");
}

TEST(UNet1D, ParametersAreNamedByLevelAndBlock) {
  Generator g(2);
  UNet1D net(3, 2, g, {.widths = {4, 6}, .blocks_per_level = 2});
  std::vector<std::string> names;
  for (auto& [n, p] : net.named_parameters()) names.push_back(n);
  const std::vector<std::string> want = {
      "down.0.0.norm.weight", "down.0.0.norm.bias", "down.0.0.conv.weight", "down.0.0.conv.bias",
      "down.0.1.norm.weight", "down.0.1.norm.bias", "down.0.1.conv.weight", "down.0.1.conv.bias",
      "bottom.0.norm.weight", "bottom.0.norm.bias", "bottom.0.conv.weight", "bottom.0.conv.bias",
      "bottom.1.norm.weight", "bottom.1.norm.bias", "bottom.1.conv.weight", "bottom.1.conv.bias",
      "up.0.0.norm.weight",   "up.0.0.norm.bias",   "up.0.0.conv.weight",   "up.0.0.conv.bias",
      "up.0.1.norm.weight",   "up.0.1.norm.bias",   "up.0.1.conv.weight",   "up.0.1.conv.bias",
      "head.weight",          "head.bias"};
  EXPECT_EQ(names, want);
  // Shapes: the decoder's first block sees the skip (4) and the upsampled bottom (6).
  auto params = net.named_parameters();
  auto shape_of = [&](const std::string& n) {
    for (auto& [name, p] : params)
      if (name == n) return p.shape();
    return Shape{};
  };
  EXPECT_EQ(shape_of("down.0.0.conv.weight"), (Shape{3, 3, 4}));
  EXPECT_EQ(shape_of("bottom.0.conv.weight"), (Shape{3, 4, 6}));
  EXPECT_EQ(shape_of("up.0.0.norm.weight"), (Shape{10}));
  EXPECT_EQ(shape_of("up.0.0.conv.weight"), (Shape{3, 10, 4}));
  EXPECT_EQ(shape_of("head.weight"), (Shape{3, 4, 2}));
  // BatchNorm statistics are buffers of every block.
  int running_means = 0;
  for (auto& [n, t] : net.named_buffers()) running_means += n.ends_with("running_mean");
  EXPECT_EQ(running_means, 6);
}

TEST(UNet1D, ParameterCountIsWhatTheBuiltNetworkHas) {
  for (const UNetOptions& o : {UNetOptions{.widths = {4, 6}, .blocks_per_level = 2}, UNetOptions{.widths = {5}},
                               UNetOptions{.widths = {3, 7, 2, 9}, .blocks_per_level = 3, .kernel = 5}}) {
    Generator g(2);
    UNet1D net(3, 2, g, o);
    std::int64_t n = 0;
    for (auto& [name, p] : net.named_parameters()) n += p.value().numel();
    EXPECT_EQ(unet_parameter_count(3, 2, o), static_cast<double>(n)) << o.widths.size() << " levels";
  }
}

TEST(UNet1D, RejectsLengthsThatDoNotHalveDepthTimes) {
  Generator g(3);
  UNet1D net(2, 2, g, {.widths = {4, 4, 4}, .blocks_per_level = 1});
  std::string e = error_of([&] { net(Var(Tensor::zeros({2, 62, 2}))); });
  EXPECT_NE(e.find("multiple of 2^depth = 4"), std::string::npos) << e;
  EXPECT_NE(e.find("T = 62"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { net(Var(Tensor::zeros({2, 64, 3}))); }).find("expected input [B, T, 2]"), std::string::npos);
  EXPECT_NE(error_of([&] { UNet1D(2, 2, g, {.widths = {}}); }).find("at least one width"), std::string::npos);
  EXPECT_NE(error_of([&] { UNet1D(2, 2, g, {.kernel = 4}); }).find("odd"), std::string::npos);
  EXPECT_NO_THROW(net(Var(Tensor::zeros({2, 8, 2}))));
}

TEST(UNet1D, TheForwardPassIsDecodeOfEncode) {
  Generator g(4);
  UNet1D net(2, 3, g, {.widths = {3, 4, 5}, .blocks_per_level = 1, .dtype = f64});
  net.eval();
  Var x(random_tensor({2, 8, 2}, 5));
  UNetFeatures f = net.encode(x);
  ASSERT_EQ(f.skips.size(), 2u);
  EXPECT_EQ(f.skips[0].shape(), (Shape{2, 8, 3}));
  EXPECT_EQ(f.skips[1].shape(), (Shape{2, 4, 4}));
  EXPECT_EQ(f.bottom.shape(), (Shape{2, 2, 5}));
  EXPECT_EQ(net.decode(f).value().to_vector(), net(x).value().to_vector());
}

TEST(UNet1D, TheFirstLevelReachesTheOutputThroughTheSkipAndThroughTheBottom) {
  Generator g(6);
  UNet1D net(2, 2, g, {.widths = {3, 4}, .blocks_per_level = 1, .dtype = f64});
  Var x(random_tensor({2, 8, 2}, 7));
  Tensor r = random_tensor({2, 8, 2}, 8);
  auto loss = [&](const Var& y) { return sum(y * Var(r)); };

  UNetFeatures f = net.encode(x);
  const Var& skip0 = f.skips[0];  // the first level's output
  const GradOptions keep{.retain_graph = true};  // the three share the encoder's graph
  Var total = grad({loss(net.decode(f))}, {skip0}, {}, keep)[0];
  // The skip path alone: the bottom cut from the first level.
  Var skip_only = grad({loss(net.decode({f.skips, f.bottom.detach()}))}, {skip0}, {}, keep)[0];
  // The deep path alone: the skip cut, the bottom still computed from the first level.
  UNetFeatures cut{{skip0.detach()}, f.bottom};
  Var deep_only = grad({loss(net.decode(cut))}, {skip0}, {}, keep)[0];
  EXPECT_GT(norm_of(skip_only), 1e-3);
  EXPECT_GT(norm_of(deep_only), 1e-3);
  // Gradients along the two paths add up to the whole.
  EXPECT_LT(max_abs_diff(total.value(), (skip_only + deep_only).value()), 1e-12);

  // And through the module's own forward, the first block's parameters get that gradient.
  Var xv(x.value(), true);
  backward(loss(net(xv)));
  for (auto& [n, p] : net.named_parameters())
    if (n.starts_with("down.0.0.conv")) {
      EXPECT_GT(norm_of(p.grad()), 1e-6) << n;
    }
}

// Σ_i r_i · y_i differentiated wrt every parameter, against central differences on the
// parameter values (moved in place), in training mode (batch statistics).
TEST(UNet1D, ParameterGradientsMatchFiniteDifferences) {
  Generator g(9);
  UNet1D net(2, 2, g, {.widths = {2, 3}, .blocks_per_level = 1, .dtype = f64});
  // Non-trivial affine BatchNorm parameters.
  for (auto& [n, p] : net.named_parameters())
    if (n.find("norm") != std::string::npos) {
      Tensor t = p.value();
      t.copy_from(random_tensor(p.shape(), std::hash<std::string>{}(n), 0.5, 1.5));
    }
  Var x(random_tensor({1, 8, 2}, 10));  // one sample: many tiny forward passes follow
  Tensor r = random_tensor({1, 8, 2}, 11);
  auto loss = [&] { return sum(net(x) * Var(r)); };
  net.zero_grad();
  backward(loss());
  const double eps = 1e-6;
  int checked = 0;
  for (auto& [n, p] : net.named_parameters()) {
    Tensor value = p.value();
    double* data = value.data<double>();
    for (std::int64_t j = 0; j < value.numel(); ++j) {
      const double saved = data[j];
      double plus, minus;
      {
        NoGradGuard no_grad;
        data[j] = saved + eps;
        plus = loss().item();
        data[j] = saved - eps;
        minus = loss().item();
        data[j] = saved;
      }
      const double numerical = (plus - minus) / (2 * eps);
      const double analytical = p.grad().defined() ? p.grad().value().to_vector()[j] : 0.0;
      EXPECT_NEAR(analytical, numerical, 1e-6 + 1e-4 * std::abs(numerical)) << n << " element " << j;
      ++checked;
    }
  }
  EXPECT_EQ(checked, net.parameter_count());
}

TEST(UNet1D, AFrozenRegressorStillTracksBatchNormStatistics) {
  // Ch. 5: the autoencoder trains behind the regressor, whose weights are frozen but whose
  // BatchNorm statistics keep updating.
  Generator g(12);
  UNet1D regressor(2, 3, g, {.widths = {3, 4}, .blocks_per_level = 1, .dtype = f64});
  UNet1D autoencoder(3, 3, g, {.widths = {3, 4}, .blocks_per_level = 1, .dtype = f64});
  regressor.requires_grad(false);
  StateDict stats = regressor.state_dict();
  const std::vector<double> before = stats.at("down.0.0.norm.running_mean").to_vector();
  Var y = autoencoder(regressor(Var(random_tensor({2, 8, 2}, 13, 1.0, 2.0))));
  backward(sum(square(y)));
  EXPECT_NE(stats.at("down.0.0.norm.running_mean").to_vector(), before);
  EXPECT_EQ(stats.at("down.0.0.norm.num_batches_tracked").item(), 1.0);
  for (auto& [n, p] : regressor.named_parameters()) EXPECT_FALSE(p.grad().defined()) << n;
  for (auto& [n, p] : autoencoder.named_parameters())
    if (n.ends_with("conv.weight")) {
      EXPECT_TRUE(p.grad().defined()) << n;
    }
}

TEST(UNet1D, LinearUpsamplingAndDepthZeroWork) {
  Generator g(14);
  UNet1D lin(2, 2, g, {.widths = {2, 3, 4}, .blocks_per_level = 1, .upsample = UpsampleMode::linear, .dtype = f64});
  EXPECT_EQ(lin(Var(random_tensor({2, 8, 2}, 15))).shape(), (Shape{2, 8, 2}));
  UNet1D flat(2, 2, g, {.widths = {3}, .blocks_per_level = 1, .dtype = f64});
  EXPECT_EQ(flat.depth(), 0);
  EXPECT_EQ(flat(Var(random_tensor({2, 5, 2}, 16))).shape(), (Shape{2, 5, 2}));
}

}  // namespace
}  // namespace mograd
