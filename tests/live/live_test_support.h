#pragma once
// What the live tests share: a small cleaner on a few Live Link Face channels, and packets.
#include <memory>
#include <string>

#include "tensor/random.h"
#include "train/live/livelink_packet.h"
#include "train/models/cleaner.h"

namespace mograd::live_test {

inline std::shared_ptr<Cleaner> small_cleaner() {
  Generator gen(7);
  CleanerConfig c{.channels = {"jawOpen", "eyeBlinkLeft", "eyeBlinkRight", "mouthClose", "browInnerUp"}};
  c.layers = 1;
  c.hidden = 16;
  auto m = std::make_shared<Cleaner>(c, gen);
  // An untrained cleaner's correction is zero (its output layer starts at 0): give that
  // layer weights so the cleaned frames differ from the captured ones.
  for (auto& [name, p] : m->named_parameters()) {
    if (name.rfind("out.", 0) != 0) continue;
    Tensor t = p.value();  // shares the parameter's storage
    float* v = t.data<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = 0.2f * static_cast<float>(gen.uniform()) - 0.1f;
  }
  m->eval();
  return m;
}

// Frame `f` of a 60 fps stream of subject `subject`, values a smooth function of f.
inline LiveLinkPacket frame(int f, const std::string& subject = "face", const std::string& device = "dev-1") {
  LiveLinkPacket p;
  p.subject = subject;
  p.device_id = device;
  p.frame_number = 36000 * 60 + f;  // 10:00:00 plus f frames
  for (std::size_t i = 0; i < kLiveLinkValues; ++i)
    p.values[i] = 0.3f + 0.2f * static_cast<float>((f * 7 + static_cast<int>(i) * 3) % 11) / 11.0f;
  return p;
}

}  // namespace mograd::live_test
