#include "train/live/live_subject.h"

#include <algorithm>
#include <utility>

#include "tensor/error.h"
#include "train/data/csv_rows.h"
#include "train/data/finite_frames.h"

namespace mograd {

namespace {
constexpr double kDay = 86400.0;
}

std::vector<std::size_t> model_slots(const Cleaner& model) {
  const auto& names = live_link_packet_names();
  std::vector<std::size_t> slots;
  std::vector<std::string> missing;
  for (const std::string& channel : model.config().channels) {
    const std::string want = csv_lower(channel);
    std::size_t i = 0;
    while (i < names.size() && csv_lower(names[i]) != want) ++i;
    if (i == names.size())
      missing.push_back(channel);
    else
      slots.push_back(i);
  }
  if (!missing.empty())
    fail("[live] the model cleans {} channel{} that a Live Link Face packet does not carry: {} (a packet holds the "
         "52 ARKit blendshapes and the head and eye rotations)",
         missing.size(), missing.size() == 1 ? "" : "s", csv_join(missing));
  return slots;
}

LiveSubject::LiveSubject(std::string device_id, std::string subject, Cleaner* model,
                         std::span<const std::size_t> slots, WeightFormat format, LiveTiming timing, bool raw)
    : device_id_(std::move(device_id)),
      subject_(std::move(subject)),
      slots_(slots.begin(), slots.end()),
      frame_(slots.size()),
      timing_(timing),
      raw_(raw) {
  if (!model) return;
  stream_ = std::make_unique<CleanerStream>(*model, format);
  channels_ = model->config().channels;
}

FrameVerdict LiveSubject::accept(LiveLinkPacket& p, const LiveFrameTime& time) {
  double t = time.seconds(day_);
  FrameVerdict verdict = FrameVerdict::cleaned;
  if (!started_) {
    verdict = FrameVerdict::new_take;
  } else {
    // Far behind the previous frame: the timecode wrapped at midnight (as CsvClock reads it).
    if (t < previous_ && previous_ - t > kDay / 2) {
      day_ += kDay;
      t += kDay;
    }
    if (t == previous_) return FrameVerdict::duplicate;
    if (t < previous_) {
      if (previous_ - t < timing_.restart_after) return FrameVerdict::late;
      verdict = FrameVerdict::new_take;
    } else if (t - previous_ > timing_.max_gap) {
      verdict = FrameVerdict::after_gap;
    }
  }
  if (verdict == FrameVerdict::new_take) ++takes_;
  const double dt = verdict == FrameVerdict::cleaned ? t - previous_ : 0.0;
  started_ = true;
  previous_ = t;
  if (!stream_) return verdict;
  if (verdict != FrameVerdict::cleaned) stream_->reset();
  for (std::size_t i = 0; i < slots_.size(); ++i) frame_[i] = p.values[slots_[i]];
  std::span<const float> cleaned = stream_->step(frame_, dt);
  if (!first_non_finite_in_frame(cleaned, channels_, stream_->frames() - 1).empty()) {
    stream_->reset();
    cleaned = stream_->step(frame_, 0.0);  // the first frame of a take: the capture itself
    verdict = FrameVerdict::nonfinite_output;
  }
  for (std::size_t i = 0; i < slots_.size(); ++i) p.values[slots_[i]] = raw_ ? cleaned[i] : std::clamp(cleaned[i], 0.0f, 1.0f);
  return verdict;
}

}  // namespace mograd
