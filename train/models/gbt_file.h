#pragma once
// The checks a GBT baseline file (<model>.gbt.json, XGBoost's JSON model, gbt.h) passes
// before XGBoost reads it. XGBoost trusts its own files: a child index out of range, a tree
// count larger than the trees present or a node that is its own child make it read out of
// bounds or walk a tree forever (issue 22). So the file is read here first, with nlohmann's
// JSON parser, and everything XGBoost indexes with is checked against what the file holds:
//   - one gbtree booster regressing with squared error, learner_model_param.num_feature =
//     the features GbtBaseline makes, num_target ≥ 1, num_class 0, a finite base_score;
//   - gbtree_model_param.num_trees = the trees present = tree_info's length, one tree per
//     output and round (num_parallel_tree 1, no leaf vectors), each tree_info an output;
//   - per tree: its id is its place, tree_param.num_nodes ≥ 1 and every per-node array that
//     long, no deleted nodes, no categorical splits;
//   - per node: children both -1 (a leaf) or both nodes of the tree, the tree acyclic and
//     whole (every node reached once from node 0, its parents[] the node that reached it),
//     split features in [0, num_feature), numbers finite, default_left 0 or 1.
// Every count is compared with arrays the file holds, so no size the file declares sizes
// anything by itself.
#include <cstdint>
#include <string>
#include <string_view>

namespace mograd {

// Fails (mograd::Error) naming `path`, the tree and the node, and what was expected, when
// `text` is not a GBT model XGBoost can read safely with `features` inputs.
void check_gbt_model_json(const std::string& path, std::string_view text, std::int64_t features);

}  // namespace mograd
