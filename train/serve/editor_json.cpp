#include "train/serve/editor_json.h"

#include <cmath>

#include "tensor/error.h"
#include "train/data/finite_frames.h"

namespace mograd::serve {
namespace {

using nlohmann::json;

// A [T, C] block of frames the page is sent; nlohmann would write a NaN as null.
void require_finite(const Tensor& x, const std::vector<std::string>& channels, const char* what) {
  if (const std::string bad = first_non_finite_frame(x, channels); !bad.empty())
    fail("[serve] {}: expected finite values, found {} (not sent)", what, bad);
}

json controls_json(const EditorSession& s, const Tensor& controls) {
  require_finite(controls, s.layout().distances, "the control curves");
  json out = json::object();
  const std::int64_t T = controls.shape()[0], D = controls.shape()[1];
  const float* c = controls.data<float>();
  for (const std::string& name : s.control_names()) {
    const std::int64_t d = s.layout().distance_index(name);
    std::vector<double> v(static_cast<std::size_t>(T));
    for (std::int64_t t = 0; t < T; ++t) v[t] = shown_value(c[t * D + d]);
    out[name] = v;
  }
  return out;
}

}  // namespace

json state_json(const EditorSession& s, const TakeState& state) {
  return {{"controls", controls_json(s, state.controls)}, {"weights", columns_json(state.weights, s.layout().channels)}};
}

json columns_json(const Tensor& x, const std::vector<std::string>& channels) {
  require_finite(x, channels, "the weights");
  const std::int64_t T = x.shape()[0], C = x.shape()[1];
  const float* p = x.data<float>();
  json out = json::array();
  for (std::int64_t c = 0; c < C; ++c) {
    std::vector<double> v(static_cast<std::size_t>(T));
    for (std::int64_t t = 0; t < T; ++t) v[t] = shown_value(p[t * C + c]);
    out.push_back(std::move(v));
  }
  return out;
}

json session_json(const EditorSession& s) {
  const EditingLayout& l = s.layout();
  json controls = json::array();
  for (const std::string& name : s.control_names()) {
    const std::int64_t d = l.distance_index(name);
    controls.push_back({{"name", name}, {"min", l.distance_min[d]}, {"max", l.distance_max[d]}, {"mean", l.distance_mean[d]}});
  }
  // The face, front view: each landmark's x, y at rest, per channel and per corrective (cm;
  // a corrective's channels index face.channels).
  const Rig& rig = s.rig();
  const std::int64_t V = rig.num_landmarks(), C = rig.num_channels();
  const float* n = rig.neutral().data<float>();
  const float* d = rig.deltas().data<float>();
  json neutral = json::array(), deltas = json::array();
  for (std::int64_t v = 0; v < V; ++v) neutral.push_back({n[v * 3], n[v * 3 + 1]});
  for (std::int64_t c = 0; c < C; ++c) {
    json per = json::array();
    for (std::int64_t v = 0; v < V; ++v) per.push_back({d[(c * V + v) * 3], d[(c * V + v) * 3 + 1]});
    deltas.push_back(std::move(per));
  }
  json correctives = json::array();
  if (!rig.correctives().empty()) {
    const float* cd = rig.corrective_deltas().data<float>();
    for (std::size_t k = 0; k < rig.correctives().size(); ++k) {
      json per = json::array();
      for (std::int64_t v = 0; v < V; ++v) per.push_back({cd[(k * V + v) * 3], cd[(k * V + v) * 3 + 1]});
      correctives.push_back({{"a", rig.correctives()[k].channel_a}, {"b", rig.correctives()[k].channel_b}, {"deltas", per}});
    }
  }
  const TakeShape shape = s.shape();
  return {{"method", s.method_name()},
          {"channels", l.channels},
          {"controls", controls},
          {"guides", s.guides()},
          {"cleaner", s.has_cleaner()},
          {"takes", shape.takes},
          {"face", {{"landmarks", rig.landmark_names()}, {"neutral", neutral}, {"deltas", deltas}, {"correctives", correctives},
                    {"channels", rig.channel_names()}}}};
}

json take_json(const EditorSession& s, std::int64_t take) {
  const EditorSession::TakeView v = s.view(take);
  const Sequence& seq = v.source.sequence;
  return {{"take", take},
          {"name", v.source.path},
          {"frames", v.current.weights.shape()[0]},
          {"fps", seq.fps},
          {"has_noisy", seq.noisy.defined()},
          {"has_visemes", !seq.visemes.empty()},
          {"missing_channels", v.source.missing_channels},
          {"original", state_json(s, v.original)},
          {"current", state_json(s, v.current)},
          {"undo", v.undo},
          {"redo", v.redo}};
}

json current_json(const EditorSession& s, std::int64_t take) {
  const EditorSession::TakeView v = s.view(take);
  return {{"take", take}, {"current", state_json(s, v.current)}, {"undo", v.undo}, {"redo", v.redo}};
}

}  // namespace mograd::serve
