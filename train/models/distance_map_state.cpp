#include "train/models/distance_map_state.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <limits>

#include "tensor/error.h"
#include "train/io/checkpoint_config.h"

namespace mograd {
namespace {

constexpr const char* kOffset = "distance_offset";
constexpr const char* kBasis = "distance_basis";
constexpr const char* kCorrectiveBasis = "distance_corrective_basis";
constexpr const char* kLegacyD0 = "distance_d0";
constexpr const char* kLegacyA = "distance_a";

// A channel or distance index; the map's constructor checks it against its sizes.
std::int64_t index_in(const std::string& item, const std::string& key, const std::string& where) {
  return parse_config_int(item, key, where, 0, std::numeric_limits<std::int64_t>::max());
}

const Tensor& weight(const StateDict& weights, const char* name, const std::string& where) {
  const auto it = weights.find(name);
  if (it == weights.end()) fail("{}: no /weights/{} (the rig's distances; not a model `mograd train regressor` wrote)", where, name);
  return it->second;
}

}  // namespace

void write_distance_map_config(const DistanceMap& map, const std::string& prefix, std::map<std::string, std::string>& config) {
  config[prefix + "distance_euclidean"] = fmt::format("{}", fmt::join(map.euclidean(), ","));
  std::vector<std::string> pairs;
  for (const RigCorrective& c : map.correctives()) pairs.push_back(fmt::format("{}:{}", c.channel_a, c.channel_b));
  config[prefix + "distance_correctives"] = fmt::format("{}", fmt::join(pairs, ","));
}

StateDict distance_map_buffers(const DistanceMap& map) {
  StateDict out{{kOffset, map.offset()}, {kBasis, map.basis()}};
  if (!map.correctives().empty()) out[kCorrectiveBasis] = map.corrective_basis();
  return out;
}

DistanceMap read_distance_map(const std::map<std::string, std::string>& config, const std::string& prefix,
                              const StateDict& weights, const std::string& where) {
  const std::string euclidean_key = prefix + "distance_euclidean", correctives_key = prefix + "distance_correctives";
  const auto euclidean_entry = config.find(euclidean_key), correctives_entry = config.find(correctives_key);
  if (euclidean_entry == config.end() && correctives_entry == config.end())  // a model of the linear rig
    return DistanceMap::linear(weight(weights, kLegacyD0, where).clone(), weight(weights, kLegacyA, where).clone());
  if (euclidean_entry == config.end() || correctives_entry == config.end())
    fail("{}: config has '{}' without '{}'", where, euclidean_entry == config.end() ? correctives_key : euclidean_key,
         euclidean_entry == config.end() ? euclidean_key : correctives_key);
  std::vector<std::int64_t> euclidean;
  for (const std::string& item : config_list(config, euclidean_key, where, true)) euclidean.push_back(index_in(item, euclidean_key, where));
  std::vector<RigCorrective> correctives;
  for (const std::string& item : config_list(config, correctives_key, where, true)) {
    const std::vector<std::string> pair = split_config_items(item, ':', correctives_key, where);
    if (pair.size() != 2) fail("{}: config '{}' holds '{}', expected channel pairs a:b separated by commas", where, correctives_key, item);
    correctives.push_back({index_in(pair[0], correctives_key, where), index_in(pair[1], correctives_key, where)});
  }
  const Tensor& offset = weight(weights, kOffset, where);
  const Tensor corrective_basis = correctives.empty() ? Tensor() : weight(weights, kCorrectiveBasis, where).clone();
  const auto D = offset.size(0) - 2 * static_cast<std::int64_t>(euclidean.size());
  try {
    return DistanceMap(offset.clone(), weight(weights, kBasis, where).clone(), corrective_basis, std::move(correctives),
                       std::move(euclidean), D);
  } catch (const Error& e) {
    fail("{}: {}", where, e.what());
  }
}

StateDict with_current_distance_names(StateDict weights) {
  for (auto [old_name, name] : {std::pair{kLegacyD0, kOffset}, {kLegacyA, kBasis}}) {
    auto it = weights.find(old_name);
    if (it == weights.end() || weights.contains(name)) continue;
    weights[name] = it->second;
    weights.erase(it);
  }
  return weights;
}

}  // namespace mograd
