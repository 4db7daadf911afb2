// A command's one-record result (train/cli/result_record.h): one set of fields, two renderings.
#include <gtest/gtest.h>

#include <cmath>

#include "train/cli/result_record.h"

namespace mograd {
namespace {

ResultRecord sample() {
  ResultRecord r("d.h5");
  r.field("file", "", "d.h5")
      .field("frames", "frames", 120LL, "120 (2.0 s)")
      .field("mse", "MSE", 0.0123456, "", 4)
      .field("", "fps", {}, "30, 60")
      .note("channels")
      .layout(4, 6)
      .field("jaw", "jaw", NAN);
  return r;
}

TEST(ResultRecord, JsonIsOneLineOfTheKeyedFieldsInOrder) {
  EXPECT_EQ(sample().render(true), "{\"file\": \"d.h5\", \"frames\": 120, \"mse\": 0.0123456, \"jaw\": null}\n");
}

TEST(ResultRecord, TextIsTheTitleThenALabelledLinePerFieldAtItsLayout) {
  EXPECT_EQ(sample().render(false),
            "d.h5\n"
            "  frames     120 (2.0 s)\n"
            "  MSE        0.0123\n"
            "  fps        30, 60\n"
            "  channels\n"
            "    jaw    -\n");
}

}  // namespace
}  // namespace mograd
