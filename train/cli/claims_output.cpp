#include "train/cli/claims_output.h"

#include "train/cli/result_table.h"

namespace mograd {

void print_claims(const std::vector<ThesisClaim>& claims, bool json, const std::string& heading) {
  ResultTable table("claims", heading,
                    {{"", "verdict"}, {"method", "claim"}, {"holds", ""}, {"detail", "detail"}});
  table.listed_as("  [{}] {}: {}");
  for (const ThesisClaim& c : claims) table.add({c.holds ? "holds" : "does not hold", c.what, c.holds, c.detail});
  table.print(json);
}

}  // namespace mograd
