#pragma once
// Training ch. 5's editing models (`mograd train regressor`), one network per face group.
//
// Ours (ch. 5.2.3–5.2.4), per group:
//   stage 1  the U-Net regressor: L = MSE(x_reg, x_gt) + β·L2(weights)
//   stage 2  the autoencoder stacked after a copy of the regressor, frozen except its
//            BatchNorm statistics (it runs in training mode); each control value is
//            salt-and-pepper noise with probability `noise`; L = MSE + α·L_distance, where
//            L_distance is the MSE of the group's loss distances (lips, eyelids) between
//            x_out and x_gt
// Holden et al. 2016 (--baseline holden), per group:
//   stage 1  the conv autoencoder: MSE(decode(encode(x)), x) + β·L2
//   stage 2  the 2-layer regressor to the frozen encoder's code: MSE(code) + β·L2,
//            validated by the MSE of decode(regressor(c)) against x_gt
// Every stage: Adam (lr 1e-3), batches of 128 windows of 64 frames overlapping by 0.75,
// lr × 0.95 after 5 epochs without a better validation loss, the best validation epoch
// kept; sequences split 0.95 / 0.05 into train / validation.
//
// β: the thesis's β = 1 on Σw² would outweigh an MSE of ~0.003 by orders of magnitude and
// pull every weight to zero (the network then predicts the mean pose), so the default is
// 1e-5 (L2 = optim/regularization.h's Σw² over the conv kernels); --beta sets it.
//
// Files, for out = M.h5: M.h5 (the whole model, once every stage is done) and, per stage,
// M.runs/<group>.<stage>.{h5,last.h5,log.csv} (train/loop/training_run.h), which is what
// --resume continues from.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/models/editing_system.h"

namespace mograd {

struct RegressorTrainOptions {
  EditingConfig architecture;
  std::string group = "speech";        // the sequences trained on (their `group` attribute)
  std::vector<std::string> heldout;    // subjects left out for testing; empty: none
  std::string data;                    // the dataset's path, for the errors of a resume that does not fit it
  std::int64_t window = 64;
  double overlap = 0.75;
  std::int64_t batch = 128;
  std::int64_t max_batches_per_epoch = 0;  // per stage; 0 = every window once per epoch
  // Each batch trains as this many chunks (regressor_stage.h): they decide the results, so
  // that `mpirun -np N` (N <= chunks) gives the bits of one process with the same chunks.
  int chunks = 1;
  double lr = 1e-3;
  double beta = 1e-5;
  double alpha = 1.0;
  double noise = 0.2;
  // Stage 2: the frozen regressor's BatchNorm statistics follow the noisy inputs (the
  // thesis), or stay those of stage 1 (false), so that the autoencoder learns on exactly
  // what the regressor gives at inference.
  bool track_stacked_statistics = true;
  double train_share = 0.95;
  std::int64_t epochs = 60;            // per stage
  std::int64_t patience = 20;          // per stage: stop after this many epochs without a better val loss (0: never)
  double budget_seconds = 0.0;         // all stages together (0: no limit); shared out by group size
  std::uint64_t seed = 1;
  std::string out;                     // M.h5
  bool resume = false;
  bool quiet = false;
  bool skip_nonfinite = false;  // TrainingRunOptions::skip_nonfinite, for every stage
};

// The sequences of `group` whose subject is (not) among `subjects`.
std::vector<Sequence> group_sequences(const Dataset& ds, const std::string& group);
std::vector<Sequence> with_subjects(const std::vector<Sequence>& sequences, const std::vector<std::string>& subjects, bool keep);

// The subjects of ds's "test" split within `group`: the default held-out set.
std::vector<std::string> test_subjects(const Dataset& ds, const std::string& group);

// The files the stages write for out = M.h5: M.runs/<group>.<stage>.{h5,last.h5,log.csv}
// of every face group and stage (ours and the baseline's), written or not.
std::vector<std::string> regressor_run_files(const std::string& out);

// Trains every group's networks on the `group` sequences of ds whose subject is not held
// out, writes options.out and returns the model. ds must have a rig.
std::unique_ptr<EditingSystem> train_editing_system(const Dataset& ds, const RegressorTrainOptions& options);

}  // namespace mograd
