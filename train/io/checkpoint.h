#pragma once
// Checkpoints: everything needed to resume a training exactly where it stopped.
//
// File layout (HDF5, readable by h5py):
//   /            attrs: format = "mograd.checkpoint", version = 1, model, step, epoch
//   /config      attrs: the model's configuration, one string attribute per key
//   /weights/<name>    the module's parameters and buffers (state_dict names)
//   /optimizer/<name>  the optimizer's (and schedule's) state
//   /rng               [6] uint64: the generator's four words, its spare normal's bits, has-spare
// Written atomically (a temporary file renamed over the old one), so an interrupted write
// leaves the previous checkpoint intact.
#include <map>
#include <optional>
#include <string>

#include "layers/module.h"
#include "optim/optimizer.h"
#include "tensor/allocation_limit.h"
#include "tensor/random.h"

namespace mograd {

struct Checkpoint {
  std::string model;  // which model this is ("cleaner", "regressor", ...): checked on load
  std::map<std::string, std::string> config;
  StateDict weights;
  StateDict optimizer;
  std::int64_t step = 0;
  std::int64_t epoch = 0;
  std::optional<GeneratorState> rng;
};

// Refuses (writing nothing) weights that are not finite: load_checkpoint would refuse the
// file, and a model saved so is lost all the same.
void save_checkpoint(const std::string& path, const Checkpoint& checkpoint);
// Reads and validates a checkpoint (finite weights, step and epoch >= 0); `expected_model`,
// when given, must match its model.
Checkpoint load_checkpoint(const std::string& path, const std::string& expected_model = "");
// Copies a checkpoint's weights into `module`, naming the file and the first mismatch.
void load_weights(Module& module, const Checkpoint& checkpoint, const std::string& path);
// Copies optimizer state (a checkpoint's, or the part of it one optimizer owns: its entries
// under `prefix`, which the error adds back to the names) into `opt`, naming the file and the
// first entry that does not fit (Optimizer::load_state_dict).
void load_optimizer_state(Optimizer& opt, const StateDict& state, const std::string& path,
                          const std::string& prefix = "");
// A resumed checkpoint's root 'step' is the steps of the optimizer it was saved with (the
// generator's, for the GAN): two counters of one thing that disagree mean the file was edited
// or mixed from two runs.
void require_step_of(const Checkpoint& checkpoint, const Optimizer& opt, const std::string& path);

// How much tensor storage building a model from `checkpoint`'s config may take
// (tensor/allocation_limit.h): four times what its weights hold as float64, plus 64 MiB for
// a small model's buffers and temporaries. The config's sizes are only the file's word; a
// network its weights cannot fill would fail to load anyway, and under this bound it fails
// before it is built, with an error, rather than asking the system for gigabytes.
std::size_t construction_budget(const Checkpoint& checkpoint);

// Returns build() — a model made from the checkpoint's config — run under that bound; `what`
// starts the error ("<file>: config declares a cleaner of 1 x LSTM(60000) over 51 channels").
template <class Build>
auto build_under_budget(const Checkpoint& checkpoint, std::string what, Build build) {
  const AllocationLimit limit(construction_budget(checkpoint), std::move(what));
  return build();
}

}  // namespace mograd
