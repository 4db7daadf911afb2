// examples/train_tiny_model.cpp: define a model, train it, save it (docs/library.md).
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/linear.h"
#include "layers/losses.h"
#include "layers/lstm.h"
#include "layers/sequential.h"
#include "optim/adam.h"
#include "train/io/checkpoint.h"
using namespace mograd;

int main(int argc, char** argv) {
  Generator gen(1);  // seeds the weights and the noise: the same run every time
  Sequential model;  // sequences are [batch, time, channels]
  model.emplace<LSTM>(1, 16, gen);    // [B, T, 1] -> [B, T, 16]
  model.emplace<Linear>(16, 1, gen);  // -> [B, T, 1]
  Adam opt(model.named_parameters(), {.lr = 1e-2});

  // The task: 16 sine waves of 64 frames, to be recovered from copies with noise of σ 0.2.
  std::vector<double> waves;
  for (int b = 0; b < 16; ++b)
    for (int t = 0; t < 64; ++t) waves.push_back(std::sin(0.2 * t + 0.4 * b));
  const Var clean(Tensor::from(waves, {16, 64, 1}));
  const Var noisy = clean + Var(rand_normal({16, 64, 1}, 0.0, 0.2, gen));

  double first = 0, last = 0;
  for (int step = 0; step < 200; ++step) {
    opt.zero_grad();
    Var loss = mse_loss(model(noisy), clean);
    backward(loss);  // every parameter's .grad()
    opt.step();
    (step == 0 ? first : last) = loss.item();
  }
  fmt::print("MSE {:.4f} -> {:.4f} (the noise's own: 0.04)\n", first, last);

  Checkpoint checkpoint;  // as `mograd` writes them: weights, optimizer state, step
  checkpoint.model = "sine_denoiser";
  checkpoint.weights = model.state_dict();
  checkpoint.optimizer = opt.state_dict();
  checkpoint.step = opt.steps();
  save_checkpoint(argc > 1 ? argv[1] : "sine_denoiser.h5", checkpoint);  // HDF5, written atomically
  return last < 0.02 ? 0 : 1;  // below half the noise: it has learnt
}
