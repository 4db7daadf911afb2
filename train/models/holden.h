#pragma once
// The baseline of ch. 5.3.1: Holden, Saito & Komura 2016 (A deep learning framework for
// character motion synthesis and editing), adapted to one face group as the thesis did.
//
//   autoencoder   encoder: Conv1D(N_out → H, k) → ELU → MaxPool1D(2)    code [B, T/2, H]
//                 decoder: Upsample1D(2) (depooling) → Conv1D(H → N_out, k)
//   regressor     Conv1D(N_cp → H, k) → ELU → MaxPool1D(2) → Conv1D(H → H, k) → ELU
//                 (2 layers, as the thesis found best), trained to the frozen encoder's code
//   output        decoder(regressor(controls))
//
// HSK16 used 256 units, filters 25 frames wide at 60 fps, ReLU and dropout; here H = 128
// and k = 15 (0.6 s at the speech set's 25 fps), ELU as in the U-Nets and no dropout, so that
// the comparison is about the architecture (one pooled code, plain depooling) rather than
// about training tricks. The thesis blames that depooling for the lost closures.
#include <memory>

#include "layers/sequential.h"
#include "tensor/random.h"
#include "train/models/group_net.h"

namespace mograd {

struct HoldenOptions {
  std::int64_t hidden = 128;
  std::int64_t kernel = 15;  // odd, so that padding kernel / 2 keeps the length
};

class HoldenNet : public GroupNet {
 public:
  HoldenNet(std::int64_t controls, std::int64_t outputs, Generator& gen, const HoldenOptions& options);
  std::string describe() const override;

  Var run(const Var& controls, EditingMethod method) override;
  bool has(EditingMethod method) const override { return method == EditingMethod::holden; }
  std::int64_t length_multiple() const override { return 2; }

  Var encode(const Var& weights) { return encoder_->forward(weights); }
  Var decode(const Var& code) { return decoder_->forward(code); }
  Var regress(const Var& controls) { return regressor_->forward(controls); }
  Sequential& encoder() { return *encoder_; }
  Sequential& decoder() { return *decoder_; }
  Sequential& regressor() { return *regressor_; }

 private:
  std::shared_ptr<Sequential> encoder_, decoder_, regressor_;
};

}  // namespace mograd
