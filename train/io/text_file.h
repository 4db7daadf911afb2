#pragma once
// Text files written atomically: the text goes to a temporary file beside the target,
// is flushed to disk, and is renamed over the target, so a reader (or a crash) sees the
// old file or the new one, never half of one. Used for CSV, SVG, logs and reports.
#include <string>
#include <string_view>

namespace mograd {

// Throws mograd::Error naming `path` when the directory is missing or a write fails; the
// temporary file is removed then.
void write_text_atomically(const std::string& path, std::string_view text);

}  // namespace mograd
