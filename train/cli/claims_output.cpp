#include "train/cli/claims_output.h"

#include <fmt/format.h>

#include "train/cli/json.h"

namespace mograd {

void print_claims(const std::vector<ThesisClaim>& claims, bool json, const std::string& heading) {
  if (json) {
    for (const ThesisClaim& c : claims)
      fmt::print("{}\n", JsonLine().field("table", "claims").field("method", c.what).field("holds", c.holds)
                             .field("detail", c.detail).str());
    return;
  }
  fmt::print("\n{}\n", heading);
  for (const ThesisClaim& c : claims) fmt::print("  [{}] {}: {}\n", c.holds ? "holds" : "does not hold", c.what, c.detail);
}

}  // namespace mograd
