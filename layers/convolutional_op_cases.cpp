// Gradient checks of the convolutional layers, in float64, through the modules' own code
// paths (Conv1D::apply, BatchNorm1D::apply, SpectralNorm::apply take the parameters as
// arguments so that finite differences can move them).
//
// Spectral norm: in training mode every call advances the power iteration and rewrites u
// and v, and the new u depends on the (perturbed) weight — so the function the finite
// differences sample would change between evaluations. The checks therefore run in eval
// mode with u and v frozen after warm-up training passes on the very weight being checked
// (so σ is the true largest singular value, as late in training). This loses nothing: in
// training the iteration runs untracked on detached values, so the recorded graph — the
// thing being checked — is the same as in eval with the updated u, v (test_spectral_norm
// checks that identity).
#include <memory>

#include "autograd/ops.h"
#include "layers/batch_norm.h"
#include "layers/conv.h"
#include "layers/linear.h"
#include "layers/op_cases.h"
#include "layers/pooling.h"
#include "layers/spectral_norm.h"
#include "layers/unet.h"

namespace mograd {
namespace {

using namespace op_case;

// Puts a spectral-norm module in eval mode with u, v converged for `weight`.
void warm_up(SpectralNorm& sn, const Tensor& weight) {
  sn.train();
  {
    NoGradGuard no_grad;
    for (int i = 0; i < 20; ++i) sn.normalized(Var(weight));
  }
  sn.eval();
}

}  // namespace

std::vector<OpCase> convolutional_op_cases() {
  std::vector<OpCase> t;
  auto add_case = [&](std::string name, int order, std::function<Inputs(Generator&)> in, VarFunction fn) {
    t.push_back({std::move(name), order, std::move(in), std::move(fn)});
  };
  Generator init(7);  // the modules' own parameters are not used: the checks pass their own

  // Cases that run a convolution use one sample: the conv kernel runs batches in parallel,
  // and waking a thread team per tiny call only slows the checks down (on a busy machine,
  // a lot). Batch coupling is covered by BatchNorm's own case.
  // Conv1D: stride 2 and padding, T = 7 (the last window ends inside the padding).
  auto conv = std::make_shared<Conv1D>(3, 2, 3, init, Conv1DOptions{.stride = 2, .padding = 1, .dtype = f64});
  add_case("conv1d_layer", 2, [](Generator& g) { return Inputs{normal(g, {1, 7, 3}), normal(g, {3, 3, 2}), normal(g, {2})}; },
           [conv](Args a) { return conv->apply(a[0], a[1], a[2]); });

  // Conv1D with its ELU fused in (the U-Net's blocks), to second order: the recorded backward.
  add_case("conv1d_elu", 2, [](Generator& g) { return Inputs{normal(g, {1, 6, 3}), normal(g, {3, 3, 2}), normal(g, {2})}; },
           [](Args a) { return conv1d_elu(a[0], a[1], a[2], {.stride = 1, .padding = 1, .dilation = 1}, 0.7); });

  // Pooling: tiled windows on an odd length (the last frame is dropped), and overlapping ones.
  add_case("max_pool1d", 2, [](Generator& g) { return Inputs{normal(g, {2, 7, 2})}; },
           [](Args a) { return max_pool1d(a[0], 2, 2); });
  add_case("max_pool1d_overlapping", 2, [](Generator& g) { return Inputs{normal(g, {1, 8, 2})}; },
           [](Args a) { return max_pool1d(a[0], 3, 2); });

  // Upsampling, ×2 and ×3 (the linear weights differ with the scale).
  add_case("upsample1d_nearest", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 2})}; },
           [](Args a) { return square(upsample1d(a[0], 2, UpsampleMode::nearest)); });
  add_case("upsample1d_linear", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 2})}; },
           [](Args a) { return square(upsample1d(a[0], 2, UpsampleMode::linear)); });
  add_case("upsample1d_linear_x3", 2, [](Generator& g) { return Inputs{normal(g, {1, 3, 2})}; },
           [](Args a) { return square(upsample1d(a[0], 3, UpsampleMode::linear)); });

  // BatchNorm1D in training mode: batch statistics over B and T, differentiated through.
  auto bn = std::make_shared<BatchNorm1D>(2, BatchNormOptions{.dtype = f64});
  add_case("batch_norm1d_train", 2,
           [](Generator& g) { return Inputs{normal(g, {2, 3, 2}), rand_uniform({2}, 0.5, 1.5, g, f64), normal(g, {2})}; },
           [bn](Args a) {
             bn->train();
             return bn->apply(a[0], a[1], a[2]);
           });
  add_case("batch_norm1d_eval", 2,
           [bn](Generator& g) {
             bn->train();
             {
               NoGradGuard no_grad;
               bn->forward(Var(normal(g, {4, 3, 2}, 2.0)));  // non-trivial running statistics
             }
             return Inputs{normal(g, {2, 3, 2}), rand_uniform({2}, 0.5, 1.5, g, f64), normal(g, {2})};
           },
           [bn](Args a) {
             bn->eval();
             return bn->apply(a[0], a[1], a[2]);
           });

  // SpectralNorm over a strided Conv1D (the critic's layer) and over a Linear.
  auto sn_conv = std::make_shared<SpectralNorm>(
      std::make_shared<Conv1D>(2, 3, 3, init, Conv1DOptions{.stride = 2, .padding = 1, .dtype = f64}), init);
  add_case("spectral_norm_conv1d", 2,
           [sn_conv](Generator& g) {
             Inputs in{normal(g, {1, 6, 2}), normal(g, {3, 2, 3}), normal(g, {3})};
             warm_up(*sn_conv, in[1]);
             return in;
           },
           [sn_conv](Args a) { return sn_conv->apply(a[0], a[1], a[2]); });
  auto sn_linear = std::make_shared<SpectralNorm>(std::make_shared<Linear>(3, 2, init, LinearOptions{.dtype = f64}), init);
  add_case("spectral_norm_linear", 2,
           [sn_linear](Generator& g) {
             Inputs in{normal(g, {2, 3}), normal(g, {3, 2}), normal(g, {2})};
             warm_up(*sn_linear, in[1]);
             return in;
           },
           [sn_linear](Args a) { return sn_linear->apply(a[0], a[1], a[2]); });

  // A tiny U-Net (depth 1, widths {2, 3}) in training mode (BatchNorm on batch statistics),
  // gradient wrt its input, which reaches every block (tests/layers/test_unet.cpp checks the
  // parameters' gradients too).
  auto unet = std::make_shared<UNet1D>(2, 2, init, UNetOptions{.widths = {2, 3}, .blocks_per_level = 1, .dtype = f64});
  add_case("unet1d", 2, [](Generator& g) { return Inputs{normal(g, {1, 8, 2})}; }, [unet](Args a) {
    unet->train();
    return unet->forward(a[0]);
  });
  return t;
}

}  // namespace mograd
