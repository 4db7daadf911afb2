#pragma once
// Reading a checkpoint's config (Checkpoint::config: one string per key) back into numbers
// and lists, with errors that name the file, the key and what was expected.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mograd {

using ConfigMap = std::map<std::string, std::string>;

// The entry, or "<path>: config has no '<key>'".
const std::string& config_value(const ConfigMap& config, const std::string& key, const std::string& path);
// An integer in [lo, hi] (hi the largest int64: no upper bound): the entry, or a cell of a
// list entry (`text`).
std::int64_t parse_config_int(const std::string& text, const std::string& key, const std::string& path,
                              std::int64_t lo, std::int64_t hi);
std::int64_t config_int(const ConfigMap& config, const std::string& key, const std::string& path, std::int64_t lo,
                        std::int64_t hi);
// A finite number in [lo, hi); `expected` says what in the error ("a probability in [0, 1)").
// parse_config_real reads the entry's text, or a cell of a list entry.
double parse_config_real(const std::string& text, const std::string& key, const std::string& path, double lo, double hi,
                         const char* expected);
double config_real(const ConfigMap& config, const std::string& key, const std::string& path, double lo, double hi,
                   const char* expected);
// "a,b,c" → {a, b, c}; an empty item is an error naming the key, and so is an empty entry
// unless the list `may_be_empty` ("" is then {}).
std::vector<std::string> config_list(const ConfigMap& config, const std::string& key, const std::string& path,
                                     bool may_be_empty = false);
// `text` split at `separator` ("1:2" of a list of pairs), with config_list's errors.
std::vector<std::string> split_config_items(const std::string& text, char separator, const std::string& key,
                                            const std::string& path);
// A list of finite numbers, or of indices in [0, bound); `count`, when not 0, is how many
// it must hold. An empty entry is an empty list.
std::vector<double> config_numbers(const ConfigMap& config, const std::string& key, const std::string& path,
                                   std::size_t count = 0);
std::vector<std::int64_t> config_indices(const ConfigMap& config, const std::string& key, const std::string& path,
                                         std::int64_t bound);
// config_list for a list of names each meant once (a model's channels): a name listed twice
// is an error naming the key, the name and both places. Loaded as it stands, such a model
// would read one channel twice and leave another alone.
std::vector<std::string> config_names(const ConfigMap& config, const std::string& key, const std::string& path);
// The same check on a list already split; `where` starts the error (the file).
void require_distinct_names(const std::vector<std::string>& names, const std::string& key, const std::string& where);

}  // namespace mograd
