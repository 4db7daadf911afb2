#pragma once
// SpectralNorm: a Conv1D or a Linear whose weight is divided by its largest singular value,
// estimated by power iteration (Miyato et al. 2018; PyTorch's torch.nn.utils.spectral_norm).
//
// The weight seen as a matrix W [out, rest], out channels first as PyTorch does: a Conv1D
// weight [K, Cin, Cout] is read as PyTorch's [Cout, Cin, K] flattened to [Cout, Cin·K], a
// Linear weight [in, out] as PyTorch's [out, in] (both: the axes reversed, then flattened),
// so u [out] and v [rest] are laid out exactly as PyTorch's weight_u and weight_v.
//
//   training forward:  without tracking, on the detached weight, `iterations` times:
//                          v ← normalize(Wᵀu),  u ← normalize(W v)
//                      stored in place in the u and v buffers;
//   every forward:     σ = uᵀ W v with u, v copies of the buffers (constants) and W tracked,
//                      W_sn = W / σ, and the wrapped layer's op runs with W_sn.
//   eval forward:      no power iteration: the stored u, v.
// normalize(a) = a / max(‖a‖, eps), eps = 1e-12. u and v start as normalised draws of a
// seeded N(0, 1) (no warm-up iterations, as torch.nn.utils.spectral_norm).
//
// Gradients flow through σ, to any order, as in PyTorch: ∂σ/∂W = u vᵀ with u, v fixed. The
// WGAN-GP penalty (a gradient of the critic differentiated again) works through it. u and
// v are cloned before they enter the graph, so the in-place update of a later forward pass
// (D(real), then D(fake), then D(interpolates)) never changes a recorded graph.
#include <memory>

#include "layers/conv.h"
#include "layers/linear.h"

namespace mograd {

struct SpectralNormOptions {
  int iterations = 1;  // power iterations per training forward pass
  double eps = 1e-12;
};

// The weight as the matrix [out, rest] (a new tensor): axes reversed, then flattened.
Tensor spectral_weight_matrix(const Tensor& weight);
// `iterations` power iterations on that matrix, in place on u [out] and v [rest]. No graph.
void power_iteration(const Tensor& weight, Tensor& u, Tensor& v, int iterations, double eps = 1e-12);
// σ = uᵀ W v, tracked through `weight` (u and v are constants), as a rank-1 [1] Var.
Var spectral_sigma(const Var& weight, const Tensor& u, const Tensor& v);

class SpectralNorm : public UnaryModule {
 public:
  SpectralNorm(std::shared_ptr<Conv1D> layer, Generator& gen, SpectralNormOptions options = {});
  SpectralNorm(std::shared_ptr<Linear> layer, Generator& gen, SpectralNormOptions options = {});
  Var forward(const Var& x) override;
  std::string describe() const override;

  // W / σ for the wrapped layer's own weight; in training mode this advances u and v first.
  Var normalized_weight();
  // The same for another weight of the same shape (gradient checks, functional use).
  Var normalized(const Var& weight);
  // The forward pass with `weight` and `bias` in place of the wrapped layer's (bias may be
  // undefined): normalized(weight), then the layer's op.
  Var apply(const Var& x, const Var& weight, const Var& bias);

  // The current estimate uᵀ W v of the wrapped weight's largest singular value (no tracking,
  // no iteration).
  double sigma() const;
  const Tensor& u() const { return *u_; }
  const Tensor& v() const { return *v_; }
  Var& weight();  // the wrapped layer's raw weight
  Var* bias();
  Conv1D* conv() { return conv_.get(); }
  Linear* linear() { return linear_.get(); }

 private:
  void init_vectors(const Tensor& weight, Generator& gen);
  Var run_layer(const Var& x, const Var& weight, const Var& bias) const;

  std::shared_ptr<Conv1D> conv_;
  std::shared_ptr<Linear> linear_;
  SpectralNormOptions options_;
  Tensor* u_ = nullptr;
  Tensor* v_ = nullptr;
};

}  // namespace mograd
