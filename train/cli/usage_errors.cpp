#include "train/cli/usage_errors.h"

#include <algorithm>
#include <cctype>
#include <fmt/format.h>

namespace mograd {
namespace {

// Insertions, deletions, substitutions and swaps of neighbours, one each: "trian" is one
// slip from "train".
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::vector<CLI::App*> subcommands_of(CLI::App& app) {
  return app.get_subcommands([](CLI::App*) { return true; });
}

std::vector<std::string> names_of(const std::vector<CLI::App*>& apps) {
  std::vector<std::string> names;
  for (const CLI::App* a : apps) names.push_back(a->get_name());
  return names;
}

// The options a word may name at `app`: its own, then (options fall through) its parents'.
std::vector<std::string> option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* a = &app; a; a = a->get_parent())
    for (const CLI::Option* o : a->get_options()) {
      for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
      for (const std::string& s : o->get_snames()) names.push_back("-" + s);
    }
  return names;
}

const CLI::Option* find_option(const CLI::App& app, const std::string& word) {
  for (const CLI::App* a = &app; a; a = a->get_parent())
    if (const CLI::Option* o = a->get_option_no_throw(word)) return o;
  return nullptr;
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string near = closest_name(word, candidates);
  return near.empty() ? "" : fmt::format(" (did you mean {}?)", near);
}

std::string listed(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) s += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return s;
}

// Where the words lead: the deepest subcommand they name, its path ("train cleaner"), and the
// first word that stood where a subcommand was needed but names none.
struct Reached {
  CLI::App* app;
  std::string path;
  std::string unknown;
};

Reached walk(CLI::App& root, const std::vector<std::string>& words) {
  Reached r{&root, "", ""};
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (w == "--") break;
    if (w.size() > 1 && w[0] == '-') {
      const CLI::Option* o = w.find('=') == std::string::npos ? find_option(*r.app, w) : nullptr;
      if (o && o->get_expected_min() > 0) ++i;  // its value is the next word
      continue;
    }
    const std::vector<CLI::App*> subs = subcommands_of(*r.app);
    const auto sub = std::find_if(subs.begin(), subs.end(), [&](const CLI::App* a) { return a->get_name() == w; });
    if (sub != subs.end()) {
      r.app = *sub;
      r.path += (r.path.empty() ? "" : " ") + w;
    } else if (!subs.empty() && r.app->get_require_subcommand_min() > 0) {
      r.unknown = w;
      return r;
    }
  }
  return r;
}

// The first word written as an option that no subcommand on the path has; a negative
// number is a value, and so is the word after an option that takes one.
std::string unknown_option(const CLI::App& app, const std::vector<std::string>& words) {
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (w == "--") break;
    const std::string name = w.substr(0, w.find('='));
    if (name.size() < 2 || name[0] != '-' || std::isdigit(static_cast<unsigned char>(name[1])) || name[1] == '.') continue;
    const CLI::Option* o = find_option(app, name);
    if (!o) return name;
    if (name.size() == w.size() && o->get_expected_min() > 0) ++i;  // its value is the next word
  }
  return "";
}

}  // namespace

std::string closest_name(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(1, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) best = c, best_distance = d;
  }
  return best;
}

std::string usage_error_message(CLI::App& app, const CLI::ParseError& e, const std::vector<std::string>& words) {
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return "";
  const Reached r = walk(app, words);
  const std::string where = r.path.empty() ? "" : r.path + ": ";
  const std::vector<std::string> subs = names_of(subcommands_of(*r.app));
  if (!r.unknown.empty())
    return fmt::format("{}unknown subcommand '{}'{}; the subcommands are {}", where, r.unknown, did_you_mean(r.unknown, subs),
                       listed(subs));
  // A word nothing took: an option no subcommand on the path has. It is the cause of an
  // ExtrasError, and of a RequiredError too when it is the required option misspelled
  // (`--dat x.h5`: "--data is required" would hide the slip).
  const std::string unknown = unknown_option(*r.app, words);
  if (!unknown.empty() && (dynamic_cast<const CLI::ExtrasError*>(&e) || dynamic_cast<const CLI::RequiredError*>(&e)))
    return fmt::format("{}unknown option {}{}", where, unknown, did_you_mean(unknown, option_names(*r.app)));
  if (!subs.empty() && r.app->get_require_subcommand_min() > 0 && r.app->get_subcommands().empty())
    return fmt::format("{}a subcommand is needed: {}", where, listed(subs));
  return fmt::format("{}{}", where, e.what());
}

}  // namespace mograd
