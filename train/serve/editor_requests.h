#pragma once
// The JSON bodies the editor's page posts (docs/editor.md lists the endpoints), parsed and
// checked against the take they address before anything touches it. Every parser throws
// mograd::Error "[serve] ..." naming the field and what was expected; the server answers
// that with 400 and the message.
//
//   edit    {"take": 0, "first": 40, "curves": {"inner_lip_vertical": [0.8, 0.9, ...], ...},
//            "preview": false}
//           the named control curves from frame `first` on (one value per frame, cm);
//           a value equal to the one the page was shown (shown_value) is one it left as it
//           was; a preview (while the mouse drags) is animated but not kept as an undo step
//   span    {"take": 0, "first": 40, "end": 120}                       frames [first, end)
//   fill    span + {"guide": "none", "seed": 7, "count": 3, "keyframes": [40, 80]}
//           (keyframes: frames inside the span whose current animation the fill keeps)
//           (the same body applies one fill: its count is ignored)
//   save    {"take": 0, "path": "out/edited.csv", "format": "csv" | "llf" | "h5"}
//   open    {"path": "takes/other.h5", "seq": "id"}
//   take    {"take": 0}                                   undo, redo, reset, reload, state
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace mograd::serve {

// A curve's value as the page is sent it: rounded to 6 decimals (a millionth of a weight,
// 10 nm of a distance). A float written as JSON otherwise takes its double's 17 digits,
// which makes an edit's answer three times larger and slower to write and parse.
double shown_value(float v);  // saves are exact

// What a request is checked against.
struct TakeShape {
  std::int64_t takes = 1;                  // takes open (valid "take": 0 .. takes-1)
  std::vector<std::int64_t> frames;        // per take
  std::vector<std::string> controls;       // the control curves a page may set
};

struct EditRequest {
  std::int64_t take = 0, first = 0;
  bool preview = false;
  std::map<std::string, std::vector<float>> curves;  // control name → values from `first`
};

struct SpanRequest {
  std::int64_t take = 0, first = 0, end = 0;
};

struct FillRequest {
  SpanRequest span;
  std::string guide = "none";
  std::uint64_t seed = 0;
  std::int64_t count = 1;                 // 1 .. kMaxFillCount candidates (apply: 1)
  std::vector<std::int64_t> keyframes;    // frames inside the span, sorted, once each (guide keyframes)
};

struct SaveRequest {
  std::int64_t take = 0;
  std::string path, format;
};

struct OpenRequest {
  std::string path, seq;
};

inline constexpr std::int64_t kMaxFillCount = 8;
// Larger bodies are refused before parsing (the server's payload limit): a 100 000-frame
// take of 12 curves is about 10 MB of JSON numbers.
inline constexpr std::size_t kMaxRequestBytes = std::size_t{16} << 20;

EditRequest parse_edit_request(std::string_view body, const TakeShape& shape);
SpanRequest parse_span_request(std::string_view body, const TakeShape& shape);
FillRequest parse_fill_request(std::string_view body, const TakeShape& shape);
SaveRequest parse_save_request(std::string_view body, const TakeShape& shape);
OpenRequest parse_open_request(std::string_view body);
std::int64_t parse_take_request(std::string_view body, const TakeShape& shape);

}  // namespace mograd::serve
