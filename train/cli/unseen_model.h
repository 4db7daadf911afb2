#pragma once
// A ch. 5 model scored on takes must not have been trained on them: each checkpoint records
// the subjects it held out (config "heldout", train/models/regressor_training.h), and every
// evaluation that scores one checks it against the subjects of its takes, for every model it
// scores (`eval regressor`'s main model and Holden's baseline, `eval inpaint`'s Table 6.4).
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/io/checkpoint.h"

namespace mograd {

// Fails naming the model, the subject and what it held out when `file` (read from `path`)
// was trained on a subject of `takes` (from `data_path`); `purpose` ends the message
// ("Table 6.4 needs a model that held out the test subjects").
void require_held_out(const Checkpoint& file, const std::string& path, const std::vector<Sequence>& takes,
                      const std::string& data_path, const std::string& purpose);

}  // namespace mograd
