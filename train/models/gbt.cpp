#include "train/models/gbt.h"

#include <xgboost/c_api.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "train/data/windows.h"
#include "train/io/checkpoint_config.h"
#include "train/io/text_file.h"
#include "train/models/gbt_file.h"

namespace mograd {
namespace {

constexpr const char* kFormat = "mograd.gbt_baseline";
constexpr std::int64_t kVersion = 1;
// More channels than any face rig has; a larger count is a corrupt attribute.
constexpr std::int64_t kMaxGbtChannels = 100000;

// XGBoost's message for the last failed call, without its time stamp and the stack trace
// it may append.
std::string last_error() {
  std::string e = XGBGetLastError();
  if (auto cut = e.find("\nStack trace"); cut != std::string::npos) e.resize(cut);
  if (auto stamp = e.find("] "); e.starts_with('[') && stamp != std::string::npos && stamp < 12) e.erase(0, stamp + 2);
  while (!e.empty() && std::isspace(static_cast<unsigned char>(e.back()))) e.pop_back();
  return e;
}

// Every XGBoost call goes through this: a non-zero return becomes a mograd::Error.
void check(int rc, std::string_view what) {
  if (rc != 0) fail("[gbt] {} failed: {}", what, last_error());
}

// A DMatrix over float32 rows [N, F] (XGBoost copies them).
class DMatrix {
 public:
  explicit DMatrix(const Tensor& rows) {
    check(XGDMatrixCreateFromMat_omp(rows.data<float>(), static_cast<bst_ulong>(rows.shape()[0]),
                                     static_cast<bst_ulong>(rows.shape()[1]), std::numeric_limits<float>::quiet_NaN(),
                                     &handle_, num_threads()),
          "XGDMatrixCreateFromMat_omp");
  }
  ~DMatrix() { XGDMatrixFree(handle_); }
  DMatrix(const DMatrix&) = delete;
  DMatrix& operator=(const DMatrix&) = delete;

  // Labels [N, G] float32, one output per column.
  void set_labels(const Tensor& labels) {
    const std::string interface = fmt::format(R"({{"data": [{}, true], "shape": [{}, {}], "typestr": "<f4", "version": 3}})",
                                              reinterpret_cast<std::uintptr_t>(labels.data<float>()), labels.shape()[0],
                                              labels.shape()[1]);
    check(XGDMatrixSetInfoFromInterface(handle_, "label", interface.c_str()), "XGDMatrixSetInfoFromInterface(label)");
  }
  DMatrixHandle get() const { return handle_; }

 private:
  DMatrixHandle handle_ = nullptr;
};

void set_param(void* booster, const char* key, const std::string& value) {
  check(XGBoosterSetParam(booster, key, value.c_str()), fmt::format("XGBoosterSetParam({} = {})", key, value));
}

std::string join(const Tensor& values) {
  std::string out;
  for (std::int64_t i = 0; i < values.numel(); ++i) out += fmt::format("{}{}", i ? "," : "", values.data<float>()[i]);
  return out;
}

// The value after "<name>-rmse:" in an XGBoosterEvalOneIter line, squared: an MSE.
double eval_mse(const char* line, const std::string& name) {
  const std::string key = name + "-rmse:";
  const char* at = std::strstr(line, key.c_str());
  if (!at) fail("[gbt] XGBoost's evaluation '{}' has no {}", line, key);
  const double rmse = std::strtod(at + key.size(), nullptr);
  return rmse * rmse;
}

// The orders 1..targets of every (frame, channel): [T·C, targets].
Tensor target_rows(const Sequence& s, std::int64_t targets) {
  const Tensor all = nonrecurrent_targets(s).reshape({-1, kBaselineOrder});
  return targets == kBaselineOrder ? all : slice(all, 1, 0, targets);
}

}  // namespace

void BoosterFree::operator()(void* booster) const noexcept { XGBoosterFree(booster); }

Tensor gbt_features(const Sequence& s) {
  const Tensor own = nonrecurrent_features(s);
  const std::int64_t T = own.shape()[0], C = s.noisy.shape()[1];
  const std::vector<double> dt = frame_deltas(s).to_vector();
  Tensor out = Tensor::empty(Shape{T * C, kGbtFeatures});
  const float* f = own.data<float>();
  float* o = out.data<float>();
  for (std::int64_t n = 0; n < T; ++n) {
    const float* frame = f + n * C * kFeaturesPerChannel;
    double velocity = 0.0, speed = 0.0;
    for (std::int64_t c = 0; c < C; ++c) {
      velocity += frame[c * kFeaturesPerChannel + 1];
      speed += std::abs(frame[c * kFeaturesPerChannel + 1]);
    }
    const double step = dt[static_cast<std::size_t>(std::max<std::int64_t>(n - 1, 0))];
    for (std::int64_t c = 0; c < C; ++c) {
      float* row = o + (n * C + c) * kGbtFeatures;
      std::memcpy(row, frame + c * kFeaturesPerChannel, sizeof(float) * kFeaturesPerChannel);
      row[kFeaturesPerChannel] = static_cast<float>(c);
      row[kFeaturesPerChannel + 1] = static_cast<float>(step);
      row[kFeaturesPerChannel + 2] = static_cast<float>(velocity / static_cast<double>(C));
      row[kFeaturesPerChannel + 3] = static_cast<float>(speed / static_cast<double>(C));
    }
  }
  return out;
}

GbtBaseline::GbtBaseline(Booster booster, std::int64_t channels, std::int64_t targets, double alpha, ColumnStats target_stats)
    : booster_(std::move(booster)), channels_(channels), targets_(targets), alpha_(alpha), target_stats_(std::move(target_stats)) {}

GbtBaseline GbtBaseline::train(const std::vector<Sequence>& train, const std::vector<Sequence>& val, const GbtOptions& o,
                               const BaselineProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (o.targets != 1 && o.targets != kBaselineOrder)
    fail("[GbtBaseline] targets must be 1 or {} (the derivative orders fitted), got {}", kBaselineOrder, o.targets);
  if (o.rounds < 1 || o.early_stopping_rounds < 1) fail("[GbtBaseline] rounds and early_stopping_rounds must be positive");
  const std::int64_t C = check_baseline_sequences(train, "GbtBaseline");
  if (check_baseline_sequences(val, "GbtBaseline") != C) fail("[GbtBaseline] validation sequences do not have {} channels", C);

  Generator gen(o.seed);
  const RowMaker rows_of = [&](const Sequence& s, Tensor& x, Tensor& y) {
    x = gbt_features(s);
    y = target_rows(s, o.targets);
  };
  RowSample rows = sample_rows(augment_by_resampling(train), C, o.max_train_rows, gen, rows_of);
  RowSample held = sample_rows(val, C, o.max_val_rows, gen, rows_of);
  ColumnStats stats = ColumnStats::fit(rows.y);
  stats.standardize(rows.y);
  stats.standardize(held.y);
  DMatrix dtrain(rows.x), dval(held.x);
  dtrain.set_labels(rows.y);
  dval.set_labels(held.y);
  rows = {};  // XGBoost holds its own copies now
  held = {};

  DMatrixHandle cache[] = {dtrain.get(), dval.get()};
  BoosterHandle raw = nullptr;
  check(XGBoosterCreate(cache, 2, &raw), "XGBoosterCreate");
  Booster booster(raw);
  for (const auto& [key, value] : std::vector<std::pair<const char*, std::string>>{
           {"tree_method", "hist"},
           {"objective", "reg:squarederror"},
           {"eval_metric", "rmse"},
           {"base_score", "0"},  // the targets are standardised: mean 0
           {"max_depth", std::to_string(o.max_depth)},
           {"eta", fmt::format("{}", o.eta)},
           {"subsample", fmt::format("{}", o.subsample)},
           {"min_child_weight", fmt::format("{}", o.min_child_weight)},
           {"lambda", fmt::format("{}", o.lambda)},
           {"max_bin", std::to_string(o.max_bin)},
           {"seed", std::to_string(gen.next_u64() >> 33)},  // XGBoost's seed is a 32-bit int
           {"nthread", std::to_string(num_threads())}})
    set_param(booster.get(), key, value);

  const char* names[] = {"train", "val"};
  double best = std::numeric_limits<double>::infinity();
  std::int64_t best_round = -1;
  for (std::int64_t round = 0; round < o.rounds && round - best_round <= o.early_stopping_rounds; ++round) {
    check(XGBoosterUpdateOneIter(booster.get(), static_cast<int>(round), dtrain.get()), "XGBoosterUpdateOneIter");
    const char* line = nullptr;
    check(XGBoosterEvalOneIter(booster.get(), static_cast<int>(round), cache, names, 2, &line), "XGBoosterEvalOneIter");
    BaselineProgress p{.step = round + 1, .steps = o.rounds, .train_loss = eval_mse(line, "train"), .val_loss = eval_mse(line, "val")};
    p.best = p.val_loss < best;
    if (p.best) {
      best = p.val_loss;
      best_round = round;
    }
    p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress) progress(p);
  }
  if (best_round < 0) fail("[GbtBaseline] the validation loss was never finite: training diverged");

  BoosterHandle kept = nullptr;
  check(XGBoosterSlice(booster.get(), 0, static_cast<int>(best_round + 1), 1, &kept), "XGBoosterSlice (the best rounds)");
  Booster out(kept);
  for (const auto& [key, value] : std::vector<std::pair<const char*, std::string>>{
           {"mograd.format", kFormat},
           {"mograd.version", std::to_string(kVersion)},
           {"mograd.channels", std::to_string(C)},
           {"mograd.order", std::to_string(kBaselineOrder)},
           {"mograd.targets", std::to_string(o.targets)},
           {"mograd.alpha", fmt::format("{}", o.alpha)},
           {"mograd.target_mean", join(stats.mean)},
           {"mograd.target_std", join(stats.std)}})
    check(XGBoosterSetAttr(out.get(), key, value.c_str()), fmt::format("XGBoosterSetAttr({})", key));
  return GbtBaseline(std::move(out), C, o.targets, o.alpha, std::move(stats));
}

std::int64_t GbtBaseline::rounds() const {
  int n = 0;
  check(XGBoosterBoostedRounds(booster_.get(), &n), "XGBoosterBoostedRounds");
  return n;
}

Tensor GbtBaseline::first_derivatives(const Sequence& s) const {
  if (s.noisy.defined() && s.noisy.rank() == 2 && s.noisy.shape()[1] != channels_)
    fail("[GbtBaseline] sequence '{}' has {} channels, the model {}", s.id, s.noisy.shape()[1], channels_);
  const Tensor rows = gbt_features(s);
  const DMatrix m(rows);
  set_param(booster_.get(), "nthread", std::to_string(num_threads()));
  const char* config = R"({"type": 0, "training": false, "iteration_begin": 0, "iteration_end": 0, "strict_shape": true})";
  const bst_ulong* shape = nullptr;
  bst_ulong dim = 0;
  const float* result = nullptr;
  check(XGBoosterPredictFromDMatrix(booster_.get(), m.get(), config, &shape, &dim, &result), "XGBoosterPredictFromDMatrix");
  const std::int64_t N = rows.shape()[0];
  if (dim != 2 || static_cast<std::int64_t>(shape[0]) != N || static_cast<std::int64_t>(shape[1]) != targets_)
    fail("[GbtBaseline] XGBoost predicted a {}-d array, expected [{}, {}]", dim, N, targets_);
  Tensor y = Tensor::empty(Shape{N, targets_});
  std::memcpy(y.data<float>(), result, sizeof(float) * static_cast<std::size_t>(N * targets_));
  target_stats_.destandardize(y);
  return (targets_ == 1 ? y : slice(y, 1, 0, 1)).reshape({s.frames(), channels_});
}

Tensor GbtBaseline::clean(const Sequence& s) const {
  return blend_first_derivative(s.noisy, first_derivatives(s), frame_deltas(s), alpha_);
}

void GbtBaseline::save(const std::string& path) const {
  bst_ulong size = 0;
  const char* bytes = nullptr;
  check(XGBoosterSaveModelToBuffer(booster_.get(), R"({"format": "json"})", &size, &bytes),
        fmt::format("XGBoosterSaveModelToBuffer (saving {})", path));
  write_text_atomically(path, std::string_view(bytes, size));
}

GbtBaseline GbtBaseline::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("{}: cannot open the GBT model: {}", path, std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] != '{')
    fail("{}: not a GBT baseline model (expected XGBoost's JSON model, as GbtBaseline::save writes)", path);
  check_gbt_model_json(path, text, kGbtFeatures);
  BoosterHandle raw = nullptr;
  check(XGBoosterCreate(nullptr, 0, &raw), "XGBoosterCreate");
  Booster booster(raw);
  if (XGBoosterLoadModelFromBuffer(booster.get(), text.data(), text.size()) != 0)
    fail("{}: XGBoost cannot read it as a model: {}", path, last_error());

  auto attr = [&](const char* key) {
    const char* value = nullptr;
    int found = 0;
    check(XGBoosterGetAttr(booster.get(), key, &value, &found), fmt::format("XGBoosterGetAttr({})", key));
    if (!found) fail("{}: an XGBoost model without mograd's attribute '{}' (not written by GbtBaseline::save)", path, key);
    return std::string(value);
  };
  const double inf = std::numeric_limits<double>::infinity();
  auto number = [&](const char* key) { return parse_config_real(attr(key), key, path, -inf, inf, "a number"); };
  auto numbers = [&](const char* key, std::int64_t count) {
    std::vector<double> values;
    std::stringstream list(attr(key));
    for (std::string item; std::getline(list, item, ',');)
      values.push_back(parse_config_real(item, key, path, -inf, inf, "a list of numbers"));
    if (static_cast<std::int64_t>(values.size()) != count)
      fail("{}: attribute '{}' holds {} values, expected {}", path, key, values.size(), count);
    return Tensor::from(values, Shape{count});
  };
  if (attr("mograd.format") != kFormat) fail("{}: attribute mograd.format is '{}', expected '{}'", path, attr("mograd.format"), kFormat);
  if (number("mograd.version") != kVersion)
    fail("{}: GBT model version {} is not supported (this mograd reads version {})", path, attr("mograd.version"), kVersion);
  if (number("mograd.order") != kBaselineOrder)
    fail("{}: the model uses derivatives of order {}, this mograd order {}", path, attr("mograd.order"), kBaselineOrder);
  // Bounded before the cast to int64 (undefined beyond its range) and before sizing by them.
  auto count = [&](const char* key, std::int64_t most) {
    const double v = number(key);
    if (!(v >= 1 && v <= static_cast<double>(most) && std::floor(v) == v))
      fail("{}: attribute '{}' is '{}', expected an integer in [1, {}]", path, key, attr(key), most);
    return static_cast<std::int64_t>(v);
  };
  const std::int64_t channels = count("mograd.channels", kMaxGbtChannels);
  const std::int64_t targets = count("mograd.targets", kBaselineOrder);
  if (targets != 1 && targets != kBaselineOrder)
    fail("{}: mograd.channels = {} and mograd.targets = {} are not a model's sizes", path, channels, targets);
  ColumnStats stats{numbers("mograd.target_mean", targets), numbers("mograd.target_std", targets)};
  return GbtBaseline(std::move(booster), channels, targets, number("mograd.alpha"), std::move(stats));
}

}  // namespace mograd
