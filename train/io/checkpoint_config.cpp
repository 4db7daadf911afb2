#include "train/io/checkpoint_config.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>

#include "tensor/error.h"

namespace mograd {

const std::string& config_value(const ConfigMap& config, const std::string& key, const std::string& path) {
  const auto it = config.find(key);
  if (it == config.end()) fail("{}: config has no '{}' (not a checkpoint of this model)", path, key);
  return it->second;
}

std::int64_t parse_config_int(const std::string& s, const std::string& key, const std::string& path, std::int64_t lo,
                              std::int64_t hi) {
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v < lo || v > hi) {
    if (hi == std::numeric_limits<std::int64_t>::max()) fail("{}: config '{}' is '{}', expected an integer ≥ {}", path, key, s, lo);
    fail("{}: config '{}' is '{}', expected an integer in [{}, {}]", path, key, s, lo, hi);
  }
  return v;
}

std::int64_t config_int(const ConfigMap& config, const std::string& key, const std::string& path, std::int64_t lo,
                        std::int64_t hi) {
  return parse_config_int(config_value(config, key, path), key, path, lo, hi);
}

double config_real(const ConfigMap& config, const std::string& key, const std::string& path, double lo, double hi,
                   const char* expected) {
  return parse_config_real(config_value(config, key, path), key, path, lo, hi, expected);
}

double parse_config_real(const std::string& s, const std::string& key, const std::string& path, double lo, double hi,
                         const char* expected) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v) || v < lo || v >= hi)
    fail("{}: config '{}' is '{}', expected {}", path, key, s, expected);
  return v;
}

std::vector<std::string> split_config_items(const std::string& s, char separator, const std::string& key,
                                            const std::string& path) {
  std::vector<std::string> out;
  for (std::size_t start = 0; start <= s.size();) {
    const std::size_t end = std::min(s.find(separator, start), s.size());
    if (end == start) fail("{}: config '{}' has an empty item in '{}'", path, key, s);
    out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

std::vector<std::string> config_list(const ConfigMap& config, const std::string& key, const std::string& path,
                                     bool may_be_empty) {
  const std::string& s = config_value(config, key, path);
  if (s.empty() && may_be_empty) return {};
  return split_config_items(s, ',', key, path);
}

std::vector<double> config_numbers(const ConfigMap& config, const std::string& key, const std::string& path,
                                   std::size_t count) {
  std::vector<double> out;
  constexpr double kLargest = std::numeric_limits<double>::max();
  for (const std::string& item : config_list(config, key, path, true))
    out.push_back(parse_config_real(item, key, path, -kLargest, kLargest, "finite numbers separated by commas"));
  if (count != 0 && out.size() != count) fail("{}: config '{}' has {} values, expected {}", path, key, out.size(), count);
  return out;
}

std::vector<std::int64_t> config_indices(const ConfigMap& config, const std::string& key, const std::string& path,
                                         std::int64_t bound) {
  std::vector<std::int64_t> out;
  for (const std::string& item : config_list(config, key, path, true)) out.push_back(parse_config_int(item, key, path, 0, bound - 1));
  return out;
}

void require_distinct_names(const std::vector<std::string>& names, const std::string& key, const std::string& where) {
  std::map<std::string, std::size_t> first;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto [it, fresh] = first.emplace(names[i], i);
    if (!fresh)
      fail("{}: config '{}' lists '{}' twice (items {} and {} of {}); each may appear once", where, key, names[i],
           it->second + 1, i + 1, names.size());
  }
}

std::vector<std::string> config_names(const ConfigMap& config, const std::string& key, const std::string& path) {
  std::vector<std::string> names = config_list(config, key, path);
  require_distinct_names(names, key, path);
  return names;
}

}  // namespace mograd
