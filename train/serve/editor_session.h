#pragma once
// What `mograd serve` edits: the models it was started with and the takes open in it
// (at most kMaxTakes, side by side), and every operation the page asks for, under one lock
// (the networks keep buffers between calls, and the HTTP server answers on several threads).
//
//   edit    set some control curves over a span; the frames whose controls changed are
//           rebuilt by the editing model, fitted to their controls and blended into the take
//           (train/models/take_edit.h, as `mograd edit` does); the others stay as they are
//   fill    the chapter 6 generator of the chosen guidance fills a span; several candidates
//           are drawn from consecutive noise seeds, and the one the animator picks is applied
//   clean   the chapter 4 cleaner runs over the whole take (its state needs the frames
//           before the span) and the span's frames are replaced
// Each change is one undo step; the controls after a fill or a clean are measured again
// from the new animation, so that a later edit starts from what is shown.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tensor/random.h"
#include "train/face/rig.h"
#include "train/models/cleaner.h"
#include "train/models/editing_system.h"
#include "train/models/inpaint_training.h"
#include "train/serve/editor_requests.h"
#include "train/serve/editor_take.h"

namespace mograd::serve {

inline constexpr std::int64_t kMaxTakes = 4;

struct EditorFiles {
  std::string model;                 // `mograd train regressor` output
  std::vector<std::string> gans;     // `mograd train inpaint` outputs (one per guidance)
  std::string cleaner;               // `mograd train cleaner` output, or ""
};

struct EditResult {
  double model_ms = 0;  // the edit's time alone: the editing model and the fit to the controls
  TakeState preview;    // a preview's state (the take's current one is unchanged)
};

class EditorSession {
 public:
  // Loads the models (paths as given on the command line) and checks they fit one another;
  // `root` is the directory the page may read and write under (absolute, canonical).
  EditorSession(const EditorFiles& files, std::filesystem::path root);

  // Opens a take (a path under the root, or an absolute one from the command line when
  // `trusted`) → its index. Fails when kMaxTakes are open or it does not fit the model.
  std::int64_t open(const std::string& path, const std::string& seq, bool trusted = false);

  TakeShape shape() const;
  const EditingLayout& layout() const { return model_->layout(); }
  const Rig& rig() const { return rig_; }
  const std::filesystem::path& root() const { return root_; }
  // The controls the page may edit (lower face, eyelids, and the upper face's brows).
  const std::vector<std::string>& control_names() const { return control_names_; }
  std::vector<std::string> guides() const;  // guidance kinds of the loaded GANs
  bool has_cleaner() const { return cleaner_ != nullptr; }
  std::string method_name() const;

  // Every accessor of a take returns a copy taken under the lock.
  struct TakeView {
    TakeSource source;
    TakeState original, current;
    std::size_t undo = 0, redo = 0;
  };
  TakeView view(std::int64_t take) const;

  EditResult edit(const EditRequest& r);
  bool undo(std::int64_t take);
  bool redo(std::int64_t take);
  void reset(std::int64_t take);  // back to the take as read (one undo step)
  // Reads the take's file again (changed on disk, say): it becomes the original and, as one
  // undo step, the current state. A file whose frame count changed is refused (the take's
  // history would not fit it; open it beside instead).
  void reload(std::int64_t take);
  // The candidates' animation over the span only: [count] of [end − first, C].
  std::vector<Tensor> fill_candidates(const FillRequest& r);
  void apply_fill(const FillRequest& r);
  void clean(const SpanRequest& r);
  // → the file written (canonical path under the root).
  std::string save(const SaveRequest& r);

 private:
  struct Gan {
    std::string path;
    InpaintNetworks nets;
    std::vector<std::int64_t> columns;  // the GAN's channels in the editing model's channels
  };
  EditorTake& take(std::int64_t index);
  const EditorTake& take(std::int64_t index) const;
  Tensor fill(const Gan& gan, const EditorTake& t, const FillRequest& r, std::uint64_t seed);
  Tensor guidance(const Gan& gan, const EditorTake& t, const FillRequest& r, const Tensor& animation) const;
  TakeState read_state(const TakeSource& source) const;
  // A path the page named, resolved under the root and checked to be a regular file (or none).
  std::filesystem::path file_under_root(const std::string& relative) const;
  const Gan& gan_for(const std::string& guide) const;

  std::filesystem::path root_;
  Generator gen_;
  std::unique_ptr<EditingSystem> model_;
  EditingMethod method_;
  Rig rig_;
  std::vector<std::string> control_names_;
  std::vector<Gan> gans_;
  std::shared_ptr<Cleaner> cleaner_;
  std::vector<std::int64_t> cleaner_columns_;
  std::string cleaner_path_;
  std::vector<EditorTake> takes_;
  mutable std::mutex mutex_;
};

}  // namespace mograd::serve
