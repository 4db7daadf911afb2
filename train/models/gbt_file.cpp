#include "train/models/gbt_file.h"

#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <vector>

#include "tensor/error.h"

namespace mograd {
namespace {

using nlohmann::json;

// XGBoost writes the root's parent as this (its kInvalidNodeId with the left-child bit cleared).
constexpr std::int64_t kRootParent = 2147483647;

// A place in the file, for messages: "<path>: tree 3 node 7".
struct Where {
  const std::string& path;
  std::string place;  // "" for the model itself

  [[noreturn]] void fail_with(const std::string& what) const {
    fail("{}: {}{}{} (a GBT baseline model: XGBoost's JSON, as GbtBaseline::save writes)", path, place,
         place.empty() ? "" : ": ", what);
  }
  Where at(const std::string& more) const { return {path, place.empty() ? more : place + " " + more}; }
};

const json& member(const json& object, const char* key, const Where& w) {
  if (!object.is_object()) w.fail_with(fmt::format("expected an object holding '{}'", key));
  const auto it = object.find(key);
  if (it == object.end()) w.fail_with(fmt::format("'{}' is missing", key));
  return *it;
}

// XGBoost writes its parameters as strings of digits ("num_trees": "2").
std::int64_t integer_param(const json& object, const char* key, const Where& w) {
  const json& v = member(object, key, w);
  const std::string* s = v.get_ptr<const std::string*>();
  std::int64_t n = 0;
  if (!s || std::from_chars(s->data(), s->data() + s->size(), n).ptr != s->data() + s->size() || s->empty())
    w.fail_with(fmt::format("'{}' is {}, expected a whole number in a string", key, v.dump()));
  return n;
}

double number_param(const json& object, const char* key, const Where& w) {
  const json& v = member(object, key, w);
  const std::string* s = v.get_ptr<const std::string*>();
  char* end = nullptr;
  const double x = s ? std::strtod(s->c_str(), &end) : NAN;
  if (!s || s->empty() || *end != '\0' || !std::isfinite(x))
    w.fail_with(fmt::format("'{}' is {}, expected a finite number in a string", key, v.dump()));
  return x;
}

void expect_param(std::int64_t got, std::int64_t expected, const char* key, const char* why, const Where& w) {
  if (got != expected) w.fail_with(fmt::format("'{}' is {}, expected {} ({})", key, got, expected, why));
}

const json& array_of(const json& object, const char* key, std::size_t length, const Where& w) {
  const json& a = member(object, key, w);
  if (!a.is_array() || a.size() != length)
    w.fail_with(fmt::format("'{}' holds {} values, expected an array of {}", key, a.is_array() ? a.size() : 0, length));
  return a;
}

// The integers of an array, each in [lo, hi].
std::vector<std::int64_t> integers(const json& object, const char* key, std::size_t length, std::int64_t lo,
                                   std::int64_t hi, const Where& w, const char* item = "node") {
  std::vector<std::int64_t> out;
  out.reserve(length);
  for (const json& v : array_of(object, key, length, w)) {
    if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
      w.at(fmt::format("{} {}", item, out.size())).fail_with(fmt::format("{} is {}, expected an integer in [{}, {}]", key, v.dump(), lo, hi));
    out.push_back(v.get<std::int64_t>());
  }
  return out;
}

void finite_numbers(const json& object, const char* key, std::size_t length, const Where& w) {
  std::size_t n = 0;
  for (const json& v : array_of(object, key, length, w)) {
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      w.at(fmt::format("node {}", n)).fail_with(fmt::format("{} is {}, expected a finite number", key, v.dump()));
    ++n;
  }
}

void empty_array(const json& object, const char* key, const Where& w) {
  const json& a = member(object, key, w);
  if (!a.is_array() || !a.empty()) w.fail_with(fmt::format("'{}' is not empty (GbtBaseline makes no categorical splits)", key));
}

// Node 0 reaches every node exactly once through its children, each child's parent is the
// node that reached it, and a node has two children or none: a tree, not a graph or a cycle.
void check_structure(const std::vector<std::int64_t>& left, const std::vector<std::int64_t>& right,
                     const std::vector<std::int64_t>& parents, const Where& w) {
  const std::size_t nodes = left.size();
  std::vector<bool> reached(nodes, false);
  std::vector<std::int64_t> todo = {0};
  reached[0] = true;
  if (parents[0] != kRootParent) w.at("node 0").fail_with(fmt::format("parents is {}, expected {} (the root)", parents[0], kRootParent));
  while (!todo.empty()) {
    const std::int64_t n = todo.back();
    todo.pop_back();
    const Where node = w.at(fmt::format("node {}", n));
    const auto at = static_cast<std::size_t>(n);
    if ((left[at] < 0) != (right[at] < 0))
      node.fail_with(fmt::format("children {} and {}: expected both -1 (a leaf) or both nodes", left[at], right[at]));
    for (const std::int64_t child : {left[at], right[at]}) {
      if (child < 0) continue;
      const auto c = static_cast<std::size_t>(child);
      if (reached[c])
        node.fail_with(fmt::format("child {} was already reached from node 0: expected a tree (no node is its own "
                                   "ancestor or shared)", child));
      if (parents[c] != n) node.fail_with(fmt::format("child {} names node {} as its parent", child, parents[c]));
      reached[c] = true;
      todo.push_back(child);
    }
  }
  for (std::size_t n = 0; n < nodes; ++n)
    if (!reached[n]) w.at(fmt::format("node {}", n)).fail_with("is not reached from node 0: expected one tree of all its nodes");
}

void check_tree(const json& tree, std::size_t index, std::int64_t features, std::size_t file_bytes, const Where& model) {
  const Where w = model.at(fmt::format("tree {}", index));
  const json& param = member(tree, "tree_param", w);
  const std::int64_t nodes = integer_param(param, "num_nodes", w);
  // Every node takes bytes in each of the arrays below: more nodes than bytes is a lie.
  if (nodes < 1 || static_cast<std::size_t>(nodes) > file_bytes)
    w.fail_with(fmt::format("'num_nodes' is {}, expected 1 to the file's {} bytes", nodes, file_bytes));
  expect_param(integer_param(param, "num_feature", w), features, "num_feature", "the model's inputs", w);
  expect_param(integer_param(param, "num_deleted", w), 0, "num_deleted", "GbtBaseline's trees delete no node", w);
  expect_param(integer_param(param, "size_leaf_vector", w), 0, "size_leaf_vector", "one value a leaf", w);
  const json& id = member(tree, "id", w);
  if (!id.is_number_integer() || id.get<std::int64_t>() != static_cast<std::int64_t>(index))
    w.fail_with(fmt::format("'id' is {}, expected {} (its place in 'trees')", id.dump(), index));
  const auto n = static_cast<std::size_t>(nodes);
  const auto left = integers(tree, "left_children", n, -1, nodes - 1, w);
  const auto right = integers(tree, "right_children", n, -1, nodes - 1, w);
  const auto parents = integers(tree, "parents", n, 0, kRootParent, w);
  (void)integers(tree, "split_indices", n, 0, features - 1, w);
  (void)integers(tree, "default_left", n, 0, 1, w);
  (void)integers(tree, "split_type", n, 0, 0, w);
  for (const char* key : {"split_conditions", "base_weights", "loss_changes", "sum_hessian"}) finite_numbers(tree, key, n, w);
  for (const char* key : {"categories", "categories_nodes", "categories_segments", "categories_sizes"}) empty_array(tree, key, w);
  check_structure(left, right, parents, w);
}

}  // namespace

void check_gbt_model_json(const std::string& path, std::string_view text, std::int64_t features) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    fail("{}: not a GBT baseline model, not JSON: {}", path, e.what());
  }
  const Where w{path, ""};
  const json& learner = member(root, "learner", w);
  const json& param = member(learner, "learner_model_param", w);
  expect_param(integer_param(param, "num_feature", w), features, "num_feature", "the features GbtBaseline makes", w);
  const std::int64_t outputs = integer_param(param, "num_target", w);
  if (outputs < 1 || static_cast<std::size_t>(outputs) > text.size())
    w.fail_with(fmt::format("'num_target' is {}, expected at least 1", outputs));
  (void)number_param(param, "base_score", w);
  // Classes would size XGBoost's outputs by a number no tree backs: GbtBaseline regresses.
  expect_param(integer_param(param, "num_class", w), 0, "num_class", "a regression model", w);
  if (const json& objective = member(member(learner, "objective", w), "name", w); objective != "reg:squarederror")
    w.fail_with(fmt::format("the objective is {}, expected \"reg:squarederror\"", objective.dump()));
  const json& booster = member(learner, "gradient_booster", w);
  if (member(booster, "name", w) != "gbtree") w.fail_with(fmt::format("the booster is {}, expected \"gbtree\"", member(booster, "name", w).dump()));
  const json& model = member(booster, "model", w);
  const json& trees = member(model, "trees", w);
  if (!trees.is_array()) w.fail_with("'trees' is not an array");
  const json& counts = member(model, "gbtree_model_param", w);
  expect_param(integer_param(counts, "num_trees", w), static_cast<std::int64_t>(trees.size()), "num_trees",
               "the trees the file holds", w);
  expect_param(integer_param(counts, "num_parallel_tree", w), 1, "num_parallel_tree", "one tree per output and round", w);
  (void)integers(model, "tree_info", trees.size(), 0, outputs - 1, w, "tree");
  for (std::size_t t = 0; t < trees.size(); ++t) check_tree(trees[t], t, features, text.size(), w);
}

}  // namespace mograd
