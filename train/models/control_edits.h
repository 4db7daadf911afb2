#pragma once
// The edits `mograd edit` applies to a take's control curves (rig distances, centimetres),
// before the editing system turns them back into animation.
//
// Edit expressions, separated by ';' (spaces anywhere are ignored):
//   edit    := target op number [ '@' range ]
//   target  := a control distance of the model (inner_lip_vertical, eyelid_left, …) or an
//              alias naming several: mouth_open (inner_lip_vertical), mouth_width
//              (inner_lip_horizontal), mouth_corners (upper_lip_to_corner_left/right),
//              eyelids (eyelid_left/right), lips_forward (nose_bridge_to_upper_lip,
//              chin_to_lower_lip), brows (the four brow heights)
//   op      := '*' scale | '+' add | '-' subtract | '=' set     (the number in cm for + - =)
//   range   := [first] ':' [end]   frames, end excluded; omitted ends mean the take's ends
//   e.g.  mouth_corners*1.3@40:120; eyelids=0.05@200:210; mouth_open+0.2
// Edits apply in order, so a later one sees the earlier ones' result.
//
// A controls CSV instead: a header naming control distances (and optionally a first
// column "frame", which is ignored), then one row per frame of the take; the named curves
// replace the take's own, the others are kept. `mograd edit --controls-out` writes one.
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tensor/tensor.h"
#include "train/models/editing_layout.h"

namespace mograd {

struct ControlEdit {
  std::vector<std::int64_t> distances;  // the columns it changes
  char op = '*';                        // '*', '+', '-' or '='
  double value = 1.0;
  std::int64_t first = 0, end = -1;     // frames [first, end); end −1: the last frame + 1
  std::string text;                     // as written, for messages
};

// Aliases and the distances they stand for.
const std::vector<std::pair<std::string, std::vector<std::string>>>& control_aliases();

// Throws mograd::Error naming the edit, the column in `text` and what was expected.
std::vector<ControlEdit> parse_control_edits(std::string_view text, const EditingLayout& layout);

// distances [T, D] float32, changed in place. Fails naming the edit when its range falls
// outside the T frames.
void apply_control_edits(Tensor& distances, const std::vector<ControlEdit>& edits);

// Replaces the curves a controls CSV names; fails naming the file, line and column.
void apply_control_csv(Tensor& distances, const std::string& path, const EditingLayout& layout);
void apply_control_csv_text(Tensor& distances, std::string_view text, const std::string& name, const EditingLayout& layout);

// The model's control curves as a controls CSV (frame, then every control distance); fails
// naming the frame and control of a value that is not finite.
std::string format_control_csv(const Tensor& distances, const EditingLayout& layout);

}  // namespace mograd
