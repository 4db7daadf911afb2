// libFuzzer target: the GBT baseline file (<model>.gbt.json, train/models/gbt_file.h) on raw
// text, as `mograd eval cleaner` reads it from beside a model. The input is the file byte for
// byte; the seeds (corpus/gbt) are small models in XGBoost's JSON, one and two trees.
// A mograd::Error is the expected outcome for bad text. What the checks accept is loaded by
// XGBoost and predicts one row, as GbtBaseline::load and first_derivatives do: a crash, a
// sanitizer report or a hang there means the checks let through something XGBoost trusts.
#include <xgboost/c_api.h>

#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "tests/fuzz/replay.h"

namespace {

void predict_one_row(std::string_view text) {
  BoosterHandle booster = nullptr;
  if (XGBoosterCreate(nullptr, 0, &booster) != 0) std::abort();
  if (XGBoosterLoadModelFromBuffer(booster, text.data(), text.size()) == 0) {
    std::vector<float> row(13, 0.5f);
    DMatrixHandle m = nullptr;
    if (XGDMatrixCreateFromMat(row.data(), 1, 13, -1.0f, &m) == 0) {
      const char* config = R"({"type": 0, "training": false, "iteration_begin": 0, "iteration_end": 0, "strict_shape": true})";
      const bst_ulong* shape = nullptr;
      bst_ulong dim = 0;
      const float* result = nullptr;
      (void)XGBoosterPredictFromDMatrix(booster, m, config, &shape, &dim, &result);
      XGDMatrixFree(m);
    }
  }
  XGBoosterFree(booster);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (mograd::fuzz::replay_gbt(text).empty()) predict_one_row(text);
  return 0;
}
