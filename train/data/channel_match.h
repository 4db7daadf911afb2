#pragma once
// A model and a dataset go together only when the model's channels are the dataset's, same
// names in the same order: a model reads and writes channels by position, so the same names
// in another order would silently relabel them (and a resumed training would go on learning
// the wrong mapping). Every command that pairs a model with a dataset — eval, a resumed
// train — refuses a mismatch through this one check.
#include <string>
#include <vector>

namespace mograd {

// Fails, naming both files, the counts and the first position where they differ.
// `model_what` says which model ("the model", "the cleaner").
void require_same_channels(const std::vector<std::string>& model_channels, const std::string& model_path,
                           const std::vector<std::string>& data_channels, const std::string& data_path,
                           const std::string& model_what = "the model");

}  // namespace mograd
