#include "train/serve/editor_requests.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "tensor/error.h"

namespace mograd::serve {

double shown_value(float v) { return std::round(static_cast<double>(v) * 1e6) / 1e6; }
namespace {

using nlohmann::json;

// Control curves are distances on a face, in centimetres: anything beyond this is a typo or
// an attack, not an animation.
constexpr double kMaxControlCm = 100.0;

json parse_object(std::string_view body) {
  if (body.size() > kMaxRequestBytes) fail("[serve] request body of {} bytes; at most {}", body.size(), kMaxRequestBytes);
  json j = json::parse(body.begin(), body.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) fail("[serve] the request body is not valid JSON");
  if (!j.is_object()) fail("[serve] the request body must be a JSON object, got {}", j.type_name());
  return j;
}

std::int64_t integer(const json& j, const char* key, std::int64_t lo, std::int64_t hi, std::int64_t fallback,
                     bool required) {
  const auto it = j.find(key);
  if (it == j.end()) {
    if (required) fail("[serve] the request has no '{}'", key);
    return fallback;
  }
  if (!it->is_number_integer()) fail("[serve] '{}' must be an integer, got {}", key, it->type_name());
  // Unsigned values above INT64_MAX are out of every range here.
  if (it->is_number_unsigned() && it->get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    fail("[serve] '{}' = {} must be in [{}, {}]", key, it->get<std::uint64_t>(), lo, hi);
  const std::int64_t v = it->get<std::int64_t>();
  if (v < lo || v > hi) fail("[serve] '{}' = {} must be in [{}, {}]", key, v, lo, hi);
  return v;
}

std::string text(const json& j, const char* key, bool required) {
  const auto it = j.find(key);
  if (it == j.end()) {
    if (required) fail("[serve] the request has no '{}'", key);
    return "";
  }
  if (!it->is_string()) fail("[serve] '{}' must be a string, got {}", key, it->type_name());
  return it->get<std::string>();
}

std::int64_t take_of(const json& j, const TakeShape& shape) {
  return integer(j, "take", 0, shape.takes - 1, 0, false);
}

std::int64_t frames_of(const TakeShape& shape, std::int64_t take) {
  if (take >= static_cast<std::int64_t>(shape.frames.size())) fail("[serve] take {} is not open", take);
  return shape.frames[take];
}

SpanRequest span_of(const json& j, const TakeShape& shape) {
  SpanRequest s;
  s.take = take_of(j, shape);
  const std::int64_t frames = frames_of(shape, s.take);
  s.first = integer(j, "first", 0, frames - 1, 0, true);
  s.end = integer(j, "end", 1, frames, 0, true);
  if (s.end <= s.first) fail("[serve] the span {}:{} is empty; 'end' must be after 'first'", s.first, s.end);
  return s;
}

FillRequest fill_of(const json& j, const TakeShape& shape, std::int64_t max_count) {
  FillRequest f;
  f.span = span_of(j, shape);
  f.guide = text(j, "guide", false);
  if (f.guide.empty()) f.guide = "none";
  const auto seed = j.find("seed");
  if (seed != j.end()) {
    if (!seed->is_number_integer() || (!seed->is_number_unsigned() && seed->get<std::int64_t>() < 0))
      fail("[serve] 'seed' must be a non-negative integer");
    f.seed = seed->get<std::uint64_t>();
  }
  f.count = integer(j, "count", 1, max_count, 1, false);
  const auto keys = j.find("keyframes");
  if (keys != j.end()) {
    if (!keys->is_array()) fail("[serve] 'keyframes' must be an array of frames");
    const std::int64_t frames = frames_of(shape, f.span.take);
    if (static_cast<std::int64_t>(keys->size()) > frames) fail("[serve] more keyframes ({}) than frames ({})", keys->size(), frames);
    for (const json& k : *keys) {
      if (!k.is_number_integer() || k.get<std::int64_t>() < 0 || k.get<std::int64_t>() >= frames ||
          (k.is_number_unsigned() && k.get<std::uint64_t>() >= static_cast<std::uint64_t>(frames)))
        fail("[serve] every keyframe must be a frame in [0, {})", frames);
      const std::int64_t frame = k.get<std::int64_t>();
      // Guidance is read only where the take is erased (inpaint_apply.h): a keyframe outside
      // the span would be ignored without a word.
      if (frame < f.span.first || frame >= f.span.end)
        fail("[serve] keyframe {} is outside the span {}:{}; keyframes guide the fill inside it", frame, f.span.first, f.span.end);
      f.keyframes.push_back(frame);
    }
    std::sort(f.keyframes.begin(), f.keyframes.end());
    f.keyframes.erase(std::unique(f.keyframes.begin(), f.keyframes.end()), f.keyframes.end());
  }
  return f;
}

}  // namespace

EditRequest parse_edit_request(std::string_view body, const TakeShape& shape) {
  const json j = parse_object(body);
  EditRequest r;
  r.take = take_of(j, shape);
  const std::int64_t frames = frames_of(shape, r.take);
  r.first = integer(j, "first", 0, frames - 1, 0, false);
  const auto preview = j.find("preview");
  if (preview != j.end()) {
    if (!preview->is_boolean()) fail("[serve] 'preview' must be true or false");
    r.preview = preview->get<bool>();
  }
  const auto curves = j.find("curves");
  if (curves == j.end() || !curves->is_object() || curves->empty())
    fail("[serve] the request needs 'curves': an object of control name → values");
  for (const auto& [name, values] : curves->items()) {
    if (std::find(shape.controls.begin(), shape.controls.end(), name) == shape.controls.end())
      fail("[serve] '{}' is not a control curve of this model", name.substr(0, 100));
    if (!values.is_array() || values.empty()) fail("[serve] curve '{}' must be a non-empty array of numbers", name);
    if (r.first + static_cast<std::int64_t>(values.size()) > frames)
      fail("[serve] curve '{}': {} values from frame {} run past the take's {} frames", name, values.size(), r.first, frames);
    std::vector<float>& out = r.curves[name];
    out.reserve(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      const json& v = values[i];
      if (!v.is_number()) fail("[serve] curve '{}' value {} must be a number, got {}", name, i, v.type_name());
      const double x = v.get<double>();
      if (!std::isfinite(x) || std::abs(x) > kMaxControlCm)
        fail("[serve] curve '{}' value {} = {} must be a distance within ±{} cm", name, i, x, kMaxControlCm);
      out.push_back(static_cast<float>(x));
    }
  }
  return r;
}

SpanRequest parse_span_request(std::string_view body, const TakeShape& shape) { return span_of(parse_object(body), shape); }

FillRequest parse_fill_request(std::string_view body, const TakeShape& shape) {
  return fill_of(parse_object(body), shape, kMaxFillCount);
}

SaveRequest parse_save_request(std::string_view body, const TakeShape& shape) {
  const json j = parse_object(body);
  SaveRequest s;
  s.take = take_of(j, shape);
  s.path = text(j, "path", true);
  s.format = text(j, "format", false);
  if (s.format.empty()) s.format = "csv";
  if (s.format != "csv" && s.format != "llf" && s.format != "h5")
    fail("[serve] 'format' must be csv, llf or h5, got '{}'", s.format.substr(0, 20));
  return s;
}

OpenRequest parse_open_request(std::string_view body) {
  const json j = parse_object(body);
  return {text(j, "path", true), text(j, "seq", false)};
}

std::int64_t parse_take_request(std::string_view body, const TakeShape& shape) {
  if (body.empty()) return 0;
  return take_of(parse_object(body), shape);
}

}  // namespace mograd::serve
