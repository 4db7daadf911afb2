#include "train/cli/bench_flops.h"

#include "tensor/conv1d.h"

namespace mograd {

namespace {
// A recurrent cell's two products over `rows`: [in] · [in, G·H] and [H] · [H, G·H].
double cell_products(double rows, std::int64_t in, std::int64_t hidden, std::int64_t gates) {
  return 2.0 * rows * static_cast<double>((in + hidden) * gates * hidden);
}
}  // namespace

double lstm_flops(double rows, std::int64_t in, std::int64_t hidden) { return cell_products(rows, in, hidden, 4); }

double gru_flops(double rows, std::int64_t in, std::int64_t hidden) { return cell_products(rows, in, hidden, 3); }

double conv1d_flops(double batch, std::int64_t out_frames, std::int64_t in, std::int64_t out, std::int64_t kernel) {
  return 2.0 * batch * static_cast<double>(out_frames * in * kernel * out);
}

double cleaner_forward_flops(const CleanerConfig& c, std::int64_t batch, std::int64_t frames) {
  const double rows = static_cast<double>(batch * (frames - 1));  // one loop step per frame after the first
  double f = 0;
  const auto cell_flops = c.cell == RecurrentCellKind::gru ? gru_flops : lstm_flops;
  for (std::int64_t l = 0; l < c.layers; ++l) f += cell_flops(rows, l == 0 ? c.input_features() : c.hidden, c.hidden);
  if (c.projects_first_residual()) f += 2.0 * rows * static_cast<double>(c.input_features() * c.hidden);
  return f + 2.0 * rows * static_cast<double>(c.hidden * c.order * c.num_channels());
}

double unet_forward_flops(std::int64_t in, std::int64_t out, const UNetOptions& o, std::int64_t batch,
                          std::int64_t frames) {
  const auto& w = o.widths;
  const std::size_t D = w.size() - 1;
  const double B = static_cast<double>(batch);
  // `blocks_per_level` blocks at length t: the first from `from` channels to `to`, the rest to→to.
  auto blocks = [&](std::int64_t from, std::int64_t to, std::int64_t t) {
    return conv1d_flops(B, t, from, to, o.kernel) + (o.blocks_per_level - 1) * conv1d_flops(B, t, to, to, o.kernel);
  };
  double f = 0;
  for (std::size_t l = 0; l < D; ++l) f += blocks(l == 0 ? in : w[l - 1], w[l], frames >> l);
  f += blocks(D == 0 ? in : w[D - 1], w[D], frames >> D);
  for (std::size_t l = 0; l < D; ++l) f += blocks(w[l] + w[l + 1], w[l], frames >> l);  // [skip, upsampled]
  return f + conv1d_flops(B, frames, w[0], out, o.kernel);
}

double generator_forward_flops(const InpaintConfig& c, std::int64_t batch, std::int64_t frames) {
  const double rows = static_cast<double>(batch * frames);
  double f = 0;
  const auto cell_flops = c.cell == RecurrentCellKind::gru ? gru_flops : lstm_flops;
  for (std::int64_t l = 0; l < c.layers; ++l)
    f += 2 * cell_flops(rows, l == 0 ? c.generator_inputs() : 2 * c.hidden, c.hidden);  // two directions
  return f + 2.0 * rows * static_cast<double>(2 * c.hidden * c.num_channels());
}

double critic_forward_flops(const InpaintConfig& c, std::int64_t batch) {
  const double B = static_cast<double>(batch);
  const Conv1dGeometry strided{.stride = 2, .padding = 1, .dilation = 1};  // inpaint_gan.h's critic
  double f = 2.0 * B * static_cast<double>(c.frames * c.num_channels() * c.distances);  // the distances' GEMM (DistanceMap; pair products and lengths are fewer)
  std::int64_t t = c.frames, in = c.critic_inputs();
  for (const std::int64_t out : c.critic_channels) {
    t = conv1d_output_length(t, 3, strided);
    f += conv1d_flops(B, t, in, out, 3);
    in = out;
  }
  return f + 2.0 * B * static_cast<double>(t * in);  // the linear score
}

// With F_G, F_D the generator's and the critic's forward passes on the batch:
//   D step: G's fill without a graph                                   F_G
//           D(Y_gt), D(Y_rec), forward and backward                    2 · 3 F_D
//           the penalty: D(U) forward, F_D; ∂D/∂U with create_graph, the input-gradient
//           products, F_D; backpropagating through both graphs: each product of either
//           has two of its size in the backward pass, 2 · 2 F_D      6 F_D
//   G step: G and D(Y_rec) forward and backward (D's weight gradients are computed too:
//           its parameters require them; the next zero_grad drops them)  3 F_G + 3 F_D
// Total 4 F_G + 15 F_D.
double inpaint_iteration_flops(const InpaintConfig& c, std::int64_t batch) {
  return 4 * generator_forward_flops(c, batch, c.frames) + 15 * critic_forward_flops(c, batch);
}

}  // namespace mograd
