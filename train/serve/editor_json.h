#pragma once
// The editor's state as the page reads it (JSON): the session (model, controls, channels,
// the rig's face for drawing, what the loaded GANs and cleaner offer) and each take's
// original and current curves, channel-major (one array of T values per curve), each value
// rounded to 6 decimals.
#include <nlohmann/json.hpp>

#include "train/serve/editor_session.h"

namespace mograd::serve {

nlohmann::json session_json(const EditorSession& session);
nlohmann::json take_json(const EditorSession& session, std::int64_t take);
// The current state of a take only (what an edit changes), with its undo and redo depths.
nlohmann::json current_json(const EditorSession& session, std::int64_t take);
// A state as current_json shows it ({"controls": ..., "weights": ...}).
nlohmann::json state_json(const EditorSession& session, const TakeState& state);
// [T, C] float32 → C arrays of T numbers (6 decimals).
// Refuses (a mograd::Error naming the frame and channel) a value that is not finite:
// nlohmann writes it as null, which the page would draw as 0.
nlohmann::json columns_json(const Tensor& x, const std::vector<std::string>& channels);

}  // namespace mograd::serve
