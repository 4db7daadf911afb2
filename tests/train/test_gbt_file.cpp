// The GBT baseline file's checks (train/models/gbt_file.h): a small valid model, written here
// as XGBoost writes its JSON, loads; each corruption the bad-input battery of issue 22 found
// (a child out of range, a tree count larger than the trees, a node its own child: crashes
// and a hang inside XGBoost) and its neighbours fail with the file, the tree and the node.
#include <gtest/gtest.h>

#include <fstream>
#include <tuple>
#include <vector>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include "train/models/gbt.h"
#include "train/models/gbt_file.h"

namespace mograd {
namespace {

using nlohmann::json;

// One tree of three nodes (split on feature 12, two leaves), over GbtBaseline's 13 features,
// with mograd's attributes: what GbtBaseline::save writes for one round.
json valid_model() {
  const json tree = {
      {"base_weights", {0.0, -0.5, 0.5}},
      {"categories", json::array()},
      {"categories_nodes", json::array()},
      {"categories_segments", json::array()},
      {"categories_sizes", json::array()},
      {"default_left", {0, 0, 0}},
      {"id", 0},
      {"left_children", {1, -1, -1}},
      {"loss_changes", {1.0, 0.0, 0.0}},
      {"parents", {2147483647, 0, 0}},
      {"right_children", {2, -1, -1}},
      {"split_conditions", {0.25, -0.5, 0.5}},
      {"split_indices", {12, 0, 0}},
      {"split_type", {0, 0, 0}},
      {"sum_hessian", {100.0, 50.0, 50.0}},
      {"tree_param", {{"num_deleted", "0"}, {"num_feature", "13"}, {"num_nodes", "3"}, {"size_leaf_vector", "0"}}}};
  const json attributes = {{"mograd.format", "mograd.gbt_baseline"}, {"mograd.version", "1"}, {"mograd.channels", "2"},
                           {"mograd.order", std::to_string(kBaselineOrder)}, {"mograd.targets", "1"},
                           {"mograd.alpha", "0.97"}, {"mograd.target_mean", "0"}, {"mograd.target_std", "1"}};
  return {{"learner",
           {{"attributes", attributes},
            {"feature_names", json::array()},
            {"feature_types", json::array()},
            {"gradient_booster",
             {{"model",
               {{"gbtree_model_param", {{"num_parallel_tree", "1"}, {"num_trees", "1"}, {"size_leaf_vector", "0"}}},
                {"tree_info", {0}},
                {"trees", {tree}}}},
              {"name", "gbtree"}}},
            {"learner_model_param",
             {{"base_score", "0E0"}, {"boost_from_average", "1"}, {"num_class", "0"}, {"num_feature", "13"}, {"num_target", "1"}}},
            {"objective", {{"name", "reg:squarederror"}, {"reg_loss_param", {{"scale_pos_weight", "1"}}}}}}},
          {"version", {1, 7, 4}}};
}

class GbtFile : public test::TempDirTest {
 protected:
  std::string write(const json& model) {
    const std::string p = path("m.gbt.json");
    std::ofstream(p) << model.dump();
    return p;
  }
  // GbtBaseline::load's error for `model`, "" when it loads.
  std::string load_error(const json& model) {
    const std::string p = write(model);
    return test::error_of([&] { (void)GbtBaseline::load(p); });
  }
  json& tree(json& model, std::size_t t = 0) { return model["learner"]["gradient_booster"]["model"]["trees"][t]; }
};

TEST_F(GbtFile, AValidModelLoads) {
  const std::string p = write(valid_model());
  const GbtBaseline gbt = GbtBaseline::load(p);
  EXPECT_EQ(gbt.rounds(), 1);
  EXPECT_EQ(gbt.alpha(), 0.97);
}

// What XGBoost itself writes passes the checks too: test_nonrecurrent.cpp's
// GbtLearnsDerivativesDeterministicallyAndRoundTrips saves a trained model and loads it.

TEST_F(GbtFile, AChildOutOfRangeIsRefusedNamingTheTreeAndNode) {
  json m = valid_model();
  tree(m)["left_children"][1] = 1000000;  // SIGSEGV inside XGBoost before the check
  const std::string e = load_error(m);
  EXPECT_NE(e.find("m.gbt.json: tree 0 node 1: left_children is 1000000, expected an integer in [-1, 2]"), std::string::npos) << e;
}

TEST_F(GbtFile, ATreeCountLargerThanTheTreesIsRefused) {
  json m = valid_model();
  m["learner"]["gradient_booster"]["model"]["gbtree_model_param"]["num_trees"] = "1000000";  // SIGSEGV before
  const std::string e = load_error(m);
  EXPECT_NE(e.find("m.gbt.json: 'num_trees' is 1000000, expected 1 (the trees the file holds)"), std::string::npos) << e;
}

TEST_F(GbtFile, ANodeThatIsItsOwnChildIsRefused) {
  json m = valid_model();
  tree(m)["left_children"][0] = 0;  // an endless loop in XGBoost's prediction before
  tree(m)["right_children"][0] = 0;
  const std::string e = load_error(m);
  EXPECT_NE(e.find("tree 0 node 0: child 0 was already reached from node 0: expected a tree"), std::string::npos) << e;
}

TEST_F(GbtFile, ACycleThroughAnotherNodeAndASharedChildAreRefused) {
  json m = valid_model();
  tree(m)["left_children"][1] = 0;
  tree(m)["right_children"][1] = 2;
  EXPECT_NE(load_error(m).find("tree 0 node 1: child 0 was already reached"), std::string::npos);
  m = valid_model();
  tree(m)["right_children"][0] = 1;
  EXPECT_NE(load_error(m).find("tree 0 node 0: child 1 was already reached"), std::string::npos);
}

TEST_F(GbtFile, NodeCountsMustAgreeAcrossTheArrays) {
  json m = valid_model();
  tree(m)["tree_param"]["num_nodes"] = "4";
  EXPECT_NE(load_error(m).find("tree 0: 'left_children' holds 3 values, expected an array of 4"), std::string::npos);
  m = valid_model();
  tree(m)["split_conditions"].push_back(1.0);
  EXPECT_NE(load_error(m).find("tree 0: 'split_conditions' holds 4 values, expected an array of 3"), std::string::npos);
  m = valid_model();
  tree(m)["tree_param"]["num_nodes"] = "99999999999";
  EXPECT_NE(load_error(m).find("'num_nodes' is 99999999999, expected 1 to the file's"), std::string::npos);
}

TEST_F(GbtFile, AFeatureOutsideTheModelsInputsIsRefused) {
  json m = valid_model();
  tree(m)["split_indices"][0] = 13;
  EXPECT_NE(load_error(m).find("tree 0 node 0: split_indices is 13, expected an integer in [0, 12]"), std::string::npos);
  m = valid_model();
  m["learner"]["learner_model_param"]["num_feature"] = "100";
  EXPECT_NE(load_error(m).find("'num_feature' is 100, expected 13"), std::string::npos);
}

TEST_F(GbtFile, HalfALeafAWrongParentAndAnUnreachedNodeAreRefused) {
  json m = valid_model();
  tree(m)["right_children"][0] = -1;
  EXPECT_NE(load_error(m).find("tree 0 node 0: children 1 and -1: expected both -1 (a leaf) or both nodes"), std::string::npos);
  m = valid_model();
  tree(m)["parents"][2] = 1;
  EXPECT_NE(load_error(m).find("tree 0 node 0: child 2 names node 1 as its parent"), std::string::npos);
  m = valid_model();
  tree(m)["left_children"][0] = -1;
  tree(m)["right_children"][0] = -1;
  EXPECT_NE(load_error(m).find("tree 0 node 1: is not reached from node 0"), std::string::npos);
}

TEST_F(GbtFile, TreeInfoAndTheTreeIdMustMatchTheTrees) {
  json m = valid_model();
  m["learner"]["gradient_booster"]["model"]["tree_info"] = {5};
  EXPECT_NE(load_error(m).find("tree 0: tree_info is 5, expected an integer in [0, 0]"), std::string::npos);
  m = valid_model();
  tree(m)["id"] = 7;
  EXPECT_NE(load_error(m).find("tree 0: 'id' is 7, expected 0"), std::string::npos);
  m = valid_model();
  tree(m)["split_conditions"][1] = "x";
  EXPECT_NE(load_error(m).find("tree 0 node 1: split_conditions is \"x\", expected a finite number"), std::string::npos);
}

TEST_F(GbtFile, AClassifierIsRefused) {
  json m = valid_model();
  m["learner"]["learner_model_param"]["num_class"] = "1000000000";
  EXPECT_NE(load_error(m).find("'num_class' is 1000000000, expected 0 (a regression model)"), std::string::npos);
  m = valid_model();
  m["learner"]["objective"]["name"] = "multi:softprob";
  EXPECT_NE(load_error(m).find("the objective is \"multi:softprob\", expected \"reg:squarederror\""), std::string::npos);
}

TEST_F(GbtFile, ChannelAndTargetCountsAreBoundedBeforeUse) {
  for (const auto& [key, value, want] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"mograd.channels", "1e300", "attribute 'mograd.channels' is '1e300', expected an integer in [1, 100000]"},
           {"mograd.channels", "-1e300", "attribute 'mograd.channels' is '-1e300', expected an integer in [1, 100000]"},
           {"mograd.channels", "2.5", "attribute 'mograd.channels' is '2.5', expected an integer in [1, 100000]"},
           {"mograd.targets", "1e19", "attribute 'mograd.targets' is '1e19', expected an integer in [1, "}}) {
    json model = valid_model();
    model["learner"]["attributes"][key] = value;
    const std::string error = load_error(model);
    EXPECT_NE(error.find(want), std::string::npos) << key << " = " << value << ": " << error;
    EXPECT_NE(error.find("m.gbt.json"), std::string::npos) << error;
  }
}

TEST_F(GbtFile, TextThatIsNotJsonNamesTheFile) {
  const std::string e = test::error_of([] { check_gbt_model_json("x.gbt.json", "{\"learner\": [", 13); });
  EXPECT_NE(e.find("x.gbt.json: not a GBT baseline model, not JSON"), std::string::npos) << e;
  EXPECT_NE(test::error_of([] { check_gbt_model_json("x.gbt.json", "{}", 13); }).find("x.gbt.json: 'learner' is missing"),
            std::string::npos);
}

}  // namespace
}  // namespace mograd
