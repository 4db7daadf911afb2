// `mograd edit`'s edit expressions and controls CSV: what they change, and the errors that
// name the edit, the column, the file and the line.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_support.h"
#include "train/models/control_edits.h"

namespace mograd {
namespace {

using test::error_of;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class ControlEdits : public ::testing::Test {
 protected:
  void SetUp() override {
    Sequence s;
    s.id = "rest";
    s.clean = Tensor::zeros({4, 34});
    layout = make_editing_layout(standard_rig(), {s});
    distances = Tensor::full({200, static_cast<std::int64_t>(layout.distances.size())}, 1.0);
  }
  float at(std::int64_t t, const std::string& name) const {
    return distances.data<float>()[t * distances.size(1) + layout.distance_index(name)];
  }
  EditingLayout layout;
  Tensor distances;
};

TEST_F(ControlEdits, AnAliasScalesBothCornersInsideItsRangeOnly) {
  const auto edits = parse_control_edits("mouth_corners*1.3@40:120", layout);
  ASSERT_EQ(edits.size(), 1u);
  EXPECT_EQ(edits[0].distances.size(), 2u);
  apply_control_edits(distances, edits);
  EXPECT_FLOAT_EQ(at(39, "upper_lip_to_corner_left"), 1.0f);
  EXPECT_FLOAT_EQ(at(40, "upper_lip_to_corner_left"), 1.3f);
  EXPECT_FLOAT_EQ(at(119, "upper_lip_to_corner_right"), 1.3f);
  EXPECT_FLOAT_EQ(at(120, "upper_lip_to_corner_right"), 1.0f);
  EXPECT_FLOAT_EQ(at(80, "inner_lip_vertical"), 1.0f);
}

TEST_F(ControlEdits, EditsApplyInOrderWithOpenRanges) {
  apply_control_edits(distances, parse_control_edits(" inner_lip_vertical = 0.5 @ 190: ; mouth_open+0.25@:10;eyelids-0.5", layout));
  EXPECT_FLOAT_EQ(at(195, "inner_lip_vertical"), 0.5f);
  EXPECT_FLOAT_EQ(at(189, "inner_lip_vertical"), 1.0f);
  EXPECT_FLOAT_EQ(at(9, "inner_lip_vertical"), 1.25f);
  EXPECT_FLOAT_EQ(at(10, "inner_lip_vertical"), 1.0f);
  EXPECT_FLOAT_EQ(at(150, "eyelid_right"), 0.5f);
  EXPECT_FLOAT_EQ(at(150, "eyelid_left"), 0.5f);
}

TEST_F(ControlEdits, ErrorsNameTheEditAndTheColumn) {
  const std::string unknown = error_of([&] { parse_control_edits("mouth_open*2; smile*1.3", layout); });
  EXPECT_TRUE(contains(unknown, "edit ' smile*1.3' at column 15: expected a control (inner_lip_vertical")) << unknown;
  EXPECT_TRUE(contains(unknown, "or an alias (mouth_open, ")) << unknown;
  const std::string loss = error_of([&] { parse_control_edits("lip_gap_mid*2", layout); });
  EXPECT_TRUE(contains(loss, "expected a control")) << loss;  // a loss distance is no input of the model
  const std::string number = error_of([&] { parse_control_edits("eyelids*x", layout); });
  EXPECT_TRUE(contains(number, "at column 9: expected a finite number, found 'x'")) << number;
  // NaN and infinities are the option's fault, said so, not the take's once edited.
  for (const char* bad : {"eyelids*nan@40:120", "eyelids+inf"}) {
    const std::string nonfinite = error_of([&] { parse_control_edits(bad, layout); });
    EXPECT_TRUE(contains(nonfinite, "expected a finite number")) << nonfinite;
  }
  const std::string op = error_of([&] { parse_control_edits("eyelids 2", layout); });
  EXPECT_TRUE(contains(op, "expected '*', '+', '-' or '='")) << op;
  const std::string range = error_of([&] { parse_control_edits("eyelids*2@40-50", layout); });
  EXPECT_TRUE(contains(range, "expected ':' between the first frame and the end")) << range;
  const std::string empty = error_of([&] { parse_control_edits("eyelids*2@50:50", layout); });
  EXPECT_TRUE(contains(empty, "the range 50:50 is empty")) << empty;
  const std::string trailing = error_of([&] { parse_control_edits("eyelids*2@1:5x", layout); });
  EXPECT_TRUE(contains(trailing, "expected '@first:end', ';' or the end of the edit, found 'x'")) << trailing;
  EXPECT_TRUE(contains(error_of([&] { parse_control_edits(" ; ", layout); }), "no edit in"));
  const std::string outside = error_of([&] { apply_control_edits(distances, parse_control_edits("eyelids*2@150:250", layout)); });
  EXPECT_TRUE(contains(outside, "edit 'eyelids*2@150:250': frames 150:250 are outside the take's 200 frames")) << outside;
}

TEST_F(ControlEdits, ACsvReplacesTheCurvesItNames) {
  distances = Tensor::full({3, distances.size(1)}, 1.0);
  apply_control_csv_text(distances, "frame,eyelid_left,inner_lip_vertical\n0,0.1,0.2\n1,0.3,0.4\n\n2, 0.5 ,0.6\n", "c.csv", layout);
  EXPECT_FLOAT_EQ(at(0, "eyelid_left"), 0.1f);
  EXPECT_FLOAT_EQ(at(2, "eyelid_left"), 0.5f);
  EXPECT_FLOAT_EQ(at(1, "inner_lip_vertical"), 0.4f);
  EXPECT_FLOAT_EQ(at(1, "eyelid_right"), 1.0f);
  // What --controls-out writes reads back to the same curves.
  Tensor copy = Tensor::zeros(distances.shape());
  apply_control_csv_text(copy, format_control_csv(distances, layout), "round.csv", layout);
  EXPECT_FLOAT_EQ(copy.data<float>()[layout.distance_index("eyelid_left")], 0.1f);
  EXPECT_FLOAT_EQ(copy.data<float>()[2 * copy.size(1) + layout.distance_index("brow_inner_left")], 1.0f);
}

TEST_F(ControlEdits, ACsvOfCurvesThatAreNotFiniteIsRefused) {
  distances = Tensor::full({3, distances.size(1)}, 1.0);
  distances.data<float>()[2 * distances.size(1) + layout.distance_index("eyelid_left")] = std::nanf("");
  const std::string error = error_of([&] { format_control_csv(distances, layout); });
  EXPECT_TRUE(contains(error, "nan at frame 2, channel")) << error;
  EXPECT_TRUE(contains(error, "(eyelid_left)")) << error;
}

TEST_F(ControlEdits, CsvErrorsNameTheFileTheLineAndTheColumn) {
  distances = Tensor::full({2, distances.size(1)}, 1.0);
  auto error = [&](const std::string& text) { return error_of([&] { apply_control_csv_text(distances, text, "c.csv", layout); }); };
  EXPECT_TRUE(contains(error("eyelid_left,jawOpen\n1,2\n3,4\n"), "c.csv:1: column 2 is 'jawOpen', expected a control")) << error("eyelid_left,jawOpen\n");
  EXPECT_TRUE(contains(error("eyelid_left\n1\nabc\n"), "c.csv:3: column 1 ('eyelid_left') is 'abc', expected a number"));
  EXPECT_TRUE(contains(error("eyelid_left,eyelid_right\n1,2\n3\n"), "c.csv:3: 1 cells, expected 2"));
  EXPECT_TRUE(contains(error("eyelid_left\n1\n"), "c.csv: 1 rows of controls, expected one per frame of the take (2)"));
  EXPECT_TRUE(contains(error("eyelid_left\n1\n2\n3\n"), "c.csv:4: more rows than the take's 2 frames"));
  EXPECT_TRUE(contains(error("eyelid_left,eyelid_left\n1,1\n2,2\n"), "c.csv:1: control 'eyelid_left' appears twice"));
  EXPECT_TRUE(contains(error_of([&] { apply_control_csv(distances, "/nonexistent/c.csv", layout); }), "/nonexistent/c.csv: cannot read"));
}

}  // namespace
}  // namespace mograd
