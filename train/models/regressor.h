#pragma once
// Ch. 5's network for one face group (Fig. 5.6): a 1D U-Net regressor from control curves
// to blendshape weights, and a U-Net autoencoder of the same shape stacked after it that
// keeps the regressor's output inside the space of plausible animation.
//
//   regressor           stage 1's network as it was at its best validation epoch: the
//                       "regressor only" row of Table 5.1
//   stacked_regressor   a copy of it, frozen in stage 2 except its BatchNorm statistics,
//                       which track the noisy inputs the autoencoder is trained on
//   autoencoder         U-Net, N_out → N_out, trained in stage 2
//
// Keeping the stage-1 regressor apart means the two rows of Table 5.1 come from exactly the
// networks the thesis compares: stage 2 changes the stacked copy's BatchNorm statistics.
#include <memory>

#include "layers/unet.h"
#include "train/models/group_net.h"

namespace mograd {

class GroupEditor : public GroupNet {
 public:
  GroupEditor(std::int64_t controls, std::int64_t outputs, Generator& gen, const UNetOptions& options);
  std::string describe() const override;

  Var run(const Var& controls, EditingMethod method) override;
  bool has(EditingMethod method) const override { return method != EditingMethod::holden; }
  std::int64_t length_multiple() const override { return regressor_->length_multiple(); }

  UNet1D& regressor() { return *regressor_; }
  UNet1D& stacked_regressor() { return *stacked_regressor_; }
  UNet1D& autoencoder() { return *autoencoder_; }
  // Copies the regressor's weights and statistics into the stacked copy (start of stage 2).
  void stack();

 private:
  std::shared_ptr<UNet1D> regressor_, stacked_regressor_, autoencoder_;
};

}  // namespace mograd
