#include "train/serve/editor_session.h"

#include <algorithm>
#include <chrono>
#include <fmt/ranges.h>

#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/cli/inpaint_guidance.h"
#include "train/data/windows.h"
#include "train/io/checkpoint.h"
#include "train/models/cleaner_training.h"
#include "train/models/inpaint_apply.h"
#include "train/models/take_edit.h"
#include "train/serve/request_guard.h"

namespace mograd::serve {
namespace {

// `wanted` as indices into `have`, or an error naming the model file that wants a channel
// the editing model lacks.
std::vector<std::int64_t> columns_of(const std::vector<std::string>& wanted, const std::vector<std::string>& have,
                                     const std::string& file, const std::string& model) {
  std::vector<std::int64_t> out;
  for (const std::string& c : wanted) {
    const auto at = std::find(have.begin(), have.end(), c);
    if (at == have.end()) fail("[serve] {} animates channel '{}', which the editing model {} does not", file, c, model);
    out.push_back(at - have.begin());
  }
  return out;
}

// Rows [first, end) of `x` replaced by `rows` (in the columns `columns`, all when empty).
Tensor with_rows(const Tensor& x, std::int64_t first, const Tensor& rows, const std::vector<std::int64_t>& columns) {
  Tensor out = x.clone();
  const std::int64_t C = x.shape()[1], n = rows.shape()[0], R = rows.shape()[1];
  float* o = out.data<float>();
  const float* r = rows.data<float>();
  for (std::int64_t t = 0; t < n; ++t)
    for (std::int64_t c = 0; c < R; ++c) o[(first + t) * C + (columns.empty() ? c : columns[c])] = r[t * R + c];
  return out;
}

Tensor rows_of(const Tensor& x, std::int64_t first, std::int64_t end) {
  std::vector<std::int64_t> idx(static_cast<std::size_t>(end - first));
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = first + static_cast<std::int64_t>(i);
  return index_select(x, 0, idx);
}

}  // namespace

EditorSession::EditorSession(const EditorFiles& files, std::filesystem::path root)
    : root_(std::move(root)), model_(EditingSystem::load(files.model)), method_(model_->methods().back()),
      rig_(standard_rig()) {
  const EditingLayout& l = model_->layout();
  for (const FaceGroup g : {FaceGroup::lower_face, FaceGroup::eyelids, FaceGroup::upper_face})
    for (const GroupLayout& gl : l.groups)
      if (gl.group == g)
        for (std::int64_t d : gl.controls) control_names_.push_back(l.distances[d]);
  // The face is drawn with the built-in rig's landmarks when the model's channels are among
  // its own (a take's dataset rig replaces it when it has one, see open()).
  const bool standard = std::all_of(l.channels.begin(), l.channels.end(), [&](const std::string& c) { return rig_.has_channel(c); });
  if (standard) rig_ = rig_.select_channels(l.channels);
  for (const std::string& path : files.gans) {
    Gan g{path, load_inpaint_networks(path, gen_), {}};
    g.columns = columns_of(g.nets.config.channels, l.channels, path, files.model);
    for (const Gan& other : gans_)
      if (other.nets.config.guide == g.nets.config.guide)
        fail("[serve] {} and {} both fill with {} guidance; give one GAN per guidance", other.path, path,
             inpaint_guide_name(g.nets.config.guide));
    gans_.push_back(std::move(g));
  }
  if (!files.cleaner.empty()) {
    cleaner_ = load_cleaner(files.cleaner, gen_);
    cleaner_columns_ = columns_of(cleaner_->config().channels, l.channels, files.cleaner, files.model);
    cleaner_path_ = files.cleaner;
  }
}

std::int64_t EditorSession::open(const std::string& path, const std::string& seq, bool trusted) {
  const std::string file = trusted ? path : file_under_root(path).string();
  TakeSource source = read_take_source(file, path, seq, layout().channels);
  source.trusted = trusted;
  TakeState state = read_state(source);
  std::lock_guard lock(mutex_);
  if (static_cast<std::int64_t>(takes_.size()) >= kMaxTakes) fail("[serve] {} takes are open already; at most {}", takes_.size(), kMaxTakes);
  // The first take's own rig draws the face (the server reads rig_ only after start-up). A
  // dataset stores no landmark names; one with the built-in rig's landmark count is taken to
  // have its landmarks (mograd's own datasets do), which the page draws by name.
  if (takes_.empty() && source.rig && source.rig->neutral.defined()) {
    const std::vector<std::string> names = standard_rig().landmark_names();
    const bool standard = source.rig->neutral.shape()[0] == static_cast<std::int64_t>(names.size());
    rig_ = Rig::from_data(*source.rig, layout().channels, standard ? names : std::vector<std::string>{});
  }
  takes_.emplace_back(std::move(source), std::move(state));
  return static_cast<std::int64_t>(takes_.size()) - 1;
}

TakeState EditorSession::read_state(const TakeSource& source) const {
  const Tensor& weights = source.sequence.clean;
  if (weights.shape()[0] < 2) fail("[serve] {}: {} frame(s); the editor needs at least 2", source.path, weights.shape()[0]);
  return {layout().measure(weights), weights};
}

std::filesystem::path EditorSession::file_under_root(const std::string& relative) const {
  std::filesystem::path file = resolve_under(root_, relative);
  require_regular_file(file, relative);
  return file;
}

TakeShape EditorSession::shape() const {
  std::lock_guard lock(mutex_);
  TakeShape s;
  s.takes = static_cast<std::int64_t>(takes_.size());
  for (const EditorTake& t : takes_) s.frames.push_back(t.frames());
  s.controls = control_names_;
  return s;
}

std::vector<std::string> EditorSession::guides() const {
  std::vector<std::string> out;
  for (const Gan& g : gans_) out.emplace_back(inpaint_guide_name(g.nets.config.guide));
  return out;
}

std::string EditorSession::method_name() const { return editing_method_name(method_); }

EditorTake& EditorSession::take(std::int64_t index) {
  if (index < 0 || index >= static_cast<std::int64_t>(takes_.size())) fail("[serve] take {} is not open", index);
  return takes_[static_cast<std::size_t>(index)];
}
const EditorTake& EditorSession::take(std::int64_t index) const { return const_cast<EditorSession*>(this)->take(index); }

EditorSession::TakeView EditorSession::view(std::int64_t index) const {
  std::lock_guard lock(mutex_);
  const EditorTake& t = take(index);
  return {t.source(), t.original(), t.current(), t.undo_depth(), t.redo_depth()};
}

EditResult EditorSession::edit(const EditRequest& r) {
  std::lock_guard lock(mutex_);
  EditorTake& t = take(r.take);
  Tensor controls = t.current().controls.clone();
  const std::int64_t D = controls.shape()[1];
  float* c = controls.data<float>();
  for (const auto& [name, values] : r.curves) {
    const std::int64_t d = layout().distance_index(name);
    for (std::size_t i = 0; i < values.size(); ++i) {
      float& now = c[(r.first + static_cast<std::int64_t>(i)) * D + d];
      // The page sends whole curves back: only a value it changed is an edit of that frame.
      if (values[i] != static_cast<float>(shown_value(now))) now = values[i];
    }
  }
  const auto start = std::chrono::steady_clock::now();
  Tensor weights = apply_control_edit(*model_, t.current().weights, t.current().controls, controls, method_);
  EditResult result;
  result.model_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (r.preview) result.preview = {controls, weights};
  else t.commit({controls, weights});
  return result;
}

bool EditorSession::undo(std::int64_t index) {
  std::lock_guard lock(mutex_);
  return take(index).undo();
}

bool EditorSession::redo(std::int64_t index) {
  std::lock_guard lock(mutex_);
  return take(index).redo();
}

void EditorSession::reset(std::int64_t index) {
  std::lock_guard lock(mutex_);
  EditorTake& t = take(index);
  t.commit(t.original());
}

void EditorSession::reload(std::int64_t index) {
  std::lock_guard lock(mutex_);
  EditorTake& t = take(index);
  const TakeSource& was = t.source();
  // A file the page opened is resolved under the root again: the path may lead elsewhere now.
  const std::string file = was.trusted ? was.file : file_under_root(was.path).string();
  TakeSource source = read_take_source(file, was.path, was.seq, layout().channels);
  source.trusted = was.trusted;
  TakeState state = read_state(source);
  if (state.weights.shape()[0] != t.frames())
    fail("[serve] {} now has {} frames, the take open has {}: its history would not fit; open the file beside instead",
         was.path, state.weights.shape()[0], t.frames());
  t.reload(std::move(source), std::move(state));
}

const EditorSession::Gan& EditorSession::gan_for(const std::string& guide) const {
  for (const Gan& g : gans_)
    if (guide == inpaint_guide_name(g.nets.config.guide)) return g;
  std::vector<std::string> have = guides();
  fail("[serve] no inpainting GAN with '{}' guidance is loaded (loaded: {}; start with --gan)", guide.substr(0, 40),
       have.empty() ? std::string("none") : fmt::format("{}", fmt::join(have, ", ")));
}

// The guidance C [T, F] of the GAN's kind for the take's current state (undefined for none).
Tensor EditorSession::guidance(const Gan& gan, const EditorTake& t, const FillRequest& r, const Tensor& animation) const {
  const TakeState& now = t.current();
  const std::int64_t T = animation.shape()[0];
  const char* guide = inpaint_guide_name(gan.nets.config.guide);
  switch (gan.nets.config.guide) {
    case InpaintGuide::none: return Tensor();
    case InpaintGuide::keyframes:
      if (r.keyframes.empty()) fail("[serve] keyframes guidance: set at least one keyframe inside the span {}:{}", r.span.first, r.span.end);
      return keyframe_guidance(r.keyframes, index_select(animation, 0, r.keyframes), T);
    case InpaintGuide::controls: {
      // The rig's control distances relative to the neutral face (inpaint_inputs.cpp).
      const std::vector<std::int64_t> idx = rig_.distance_indices(kRoleControl);
      Tensor g = index_select(now.controls, 1, idx);
      float* p = g.data<float>();
      const float* d0 = layout().rig_distances.at_neutral().data<float>();
      const std::int64_t K = static_cast<std::int64_t>(idx.size());
      for (std::int64_t i = 0; i < T * K; ++i) p[i] -= d0[idx[i % K]];
      return g;
    }
    case InpaintGuide::noisy:
    case InpaintGuide::visemes: break;
  }
  // The take's own track, as `mograd inpaint` reads a dataset's; its message would name the
  // command line's options, so a take without one is refused here in the page's words.
  Sequence s = t.source().sequence;
  const bool noisy = gan.nets.config.guide == InpaintGuide::noisy;
  if (noisy ? !s.noisy.defined() : s.visemes.empty())
    fail("[serve] {} guidance reads the take's {}, and {} has none (a mograd dataset can hold them, a CSV cannot)", guide,
         noisy ? "noisy track" : "visemes", t.source().path);
  s.clean = animation;
  if (s.noisy.defined()) s.noisy = index_select(s.noisy, 1, gan.columns);
  return read_inpaint_guidance(gan.nets.config.guide, {}, s, gan.nets.config.channels, gan.path);
}

Tensor EditorSession::fill(const Gan& gan, const EditorTake& t, const FillRequest& r, std::uint64_t seed) {
  const Tensor animation = index_select(t.current().weights, 1, gan.columns);
  Tensor filled = inpaint_take(*gan.nets.gen, animation, {{r.span.first, r.span.end}}, guidance(gan, t, r, animation), seed);
  // A keyframe is a pose the animator keeps: the GAN, guided by every keyframe, generates the
  // frames between them, and its own output at a keyframe (which training pulls towards the
  // keyframe but does not pin) gives way to the keyframe itself.
  if (gan.nets.config.guide == InpaintGuide::keyframes)
    for (const std::int64_t k : r.keyframes) filled = with_rows(filled, k, rows_of(animation, k, k + 1), {});
  return rows_of(filled, r.span.first, r.span.end);
}

std::vector<Tensor> EditorSession::fill_candidates(const FillRequest& r) {
  std::lock_guard lock(mutex_);
  const Gan& gan = gan_for(r.guide);
  const EditorTake& t = take(r.span.take);
  std::vector<Tensor> out;
  for (std::int64_t k = 0; k < r.count; ++k) {
    const Tensor rows = fill(gan, t, r, r.seed + static_cast<std::uint64_t>(k));
    out.push_back(rows_of(with_rows(t.current().weights, r.span.first, rows, gan.columns), r.span.first, r.span.end));
  }
  return out;
}

void EditorSession::apply_fill(const FillRequest& r) {
  std::lock_guard lock(mutex_);
  const Gan& gan = gan_for(r.guide);
  EditorTake& t = take(r.span.take);
  const Tensor weights = with_rows(t.current().weights, r.span.first, fill(gan, t, r, r.seed), gan.columns);
  t.commit({layout().measure(weights), weights});
}

void EditorSession::clean(const SpanRequest& r) {
  std::lock_guard lock(mutex_);
  if (!cleaner_) fail("[serve] no cleaner is loaded (start with --cleaner)");
  EditorTake& t = take(r.take);
  Sequence s = t.source().sequence;
  const Tensor cleaned = cleaner_->clean(index_select(t.current().weights, 1, cleaner_columns_), frame_deltas(s));
  const Tensor weights = with_rows(t.current().weights, r.first, rows_of(cleaned, r.first, r.end), cleaner_columns_);
  t.commit({layout().measure(weights), weights});
}

std::string EditorSession::save(const SaveRequest& r) {
  const std::filesystem::path file = file_under_root(r.path);
  const std::string ext = file.extension().string();
  if ((r.format == "h5") != (ext == ".h5"))
    fail("[serve] '{}': format {} is written to a {} file", r.path.substr(0, 200), r.format, r.format == "h5" ? ".h5" : ".csv");
  if (r.format != "h5" && ext != ".csv") fail("[serve] '{}': CSV output needs a .csv name", r.path.substr(0, 200));
  std::lock_guard lock(mutex_);
  const EditorTake& t = take(r.take);
  write_take(file.string(), r.format, t.source(), t.current().weights, layout().channels);
  return file.string();
}

}  // namespace mograd::serve
