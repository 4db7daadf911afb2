#include "train/models/inpaint_apply.h"

#include <algorithm>
#include <charconv>
#include <string_view>

#include "autograd/var.h"
#include "tensor/error.h"
#include "tensor/random.h"
#include "train/face/visemes.h"

namespace mograd {
namespace {

std::int64_t parse_frame(std::string_view cell, const std::string& text, std::size_t range) {
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
  if (cell.empty() || ec != std::errc() || end != cell.data() + cell.size())
    fail("--mask '{}': range {} has '{}' where a frame index (an integer) was expected", text, range, cell);
  return v;
}

}  // namespace

std::vector<FrameGap> parse_frame_ranges(const std::string& text, std::int64_t frames) {
  std::vector<FrameGap> ranges;
  std::string_view rest = text;
  for (std::size_t i = 1; !rest.empty() || ranges.empty(); ++i) {
    const std::string_view item = rest.substr(0, rest.find(','));
    rest = item.size() < rest.size() ? rest.substr(item.size() + 1) : std::string_view();
    const std::size_t colon = item.find(':');
    if (colon == std::string_view::npos)
      fail("--mask '{}': range {} is '{}', expected a:b (frames a to b − 1)", text, i, item);
    const FrameGap r{parse_frame(item.substr(0, colon), text, i), parse_frame(item.substr(colon + 1), text, i)};
    if (r.begin >= r.end) fail("--mask '{}': range {} ({}:{}) is empty, expected a < b", text, i, r.begin, r.end);
    if (r.begin < 0 || r.end > frames)
      fail("--mask '{}': range {} ({}:{}) is outside the take's frames 0:{}", text, i, r.begin, r.end, frames);
    ranges.push_back(r);
    if (rest.empty() && text.back() == ',') fail("--mask '{}': ends with ',', expected another range a:b", text);
  }
  std::sort(ranges.begin(), ranges.end(), [](const FrameGap& a, const FrameGap& b) { return a.begin < b.begin; });
  for (std::size_t i = 1; i < ranges.size(); ++i)
    if (ranges[i].begin < ranges[i - 1].end)
      fail("--mask '{}': ranges {}:{} and {}:{} overlap, expected disjoint ranges", text, ranges[i - 1].begin,
           ranges[i - 1].end, ranges[i].begin, ranges[i].end);
  return ranges;
}

std::vector<float> gap_mask(const std::vector<FrameGap>& gaps, std::int64_t frames) {
  std::vector<float> m(static_cast<std::size_t>(frames), 0.0f);
  for (const FrameGap& g : gaps) std::fill(m.begin() + g.begin, m.begin() + g.end, 1.0f);
  return m;
}

Tensor keyframe_guidance(const std::vector<std::int64_t>& frames, const Tensor& values, std::int64_t total_frames) {
  const std::int64_t N = values.shape()[1];
  Tensor c = Tensor::zeros({total_frames, N + 1});
  const float* v = values.data<float>();
  float* out = c.data<float>();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::int64_t t = frames[k];
    if (t < 0 || t >= total_frames) fail("[inpaint] keyframe {} is outside the take's frames 0..{}", t, total_frames - 1);
    std::copy(v + k * N, v + (k + 1) * N, out + t * (N + 1));
    out[t * (N + 1) + N] = 1.0f;
  }
  return c;
}

Tensor viseme_guidance(const std::vector<int>& classes) {
  const auto T = static_cast<std::int64_t>(classes.size());
  Tensor c = Tensor::zeros({T, kNumVisemes});
  float* out = c.data<float>();
  for (std::int64_t t = 0; t < T; ++t) {
    if (classes[t] < 0 || classes[t] >= kNumVisemes)
      fail("[inpaint] frame {}: viseme class {} outside 0..{}", t, classes[t], kNumVisemes - 1);
    out[t * kNumVisemes + classes[t]] = 1.0f;
  }
  return c;
}

Tensor inpaint_take(InpaintGenerator& generator, const Tensor& animation, const std::vector<FrameGap>& gaps,
                    const Tensor& guidance, std::uint64_t seed) {
  const std::int64_t T = animation.shape()[0], N = animation.shape()[1];
  const std::vector<float> m = gap_mask(gaps, T);
  Tensor masked = animation.clone().reshape({1, T, N});
  float* xm = masked.data<float>();
  for (std::int64_t t = 0; t < T; ++t)
    if (m[t] != 0.0f) std::fill(xm + t * N, xm + (t + 1) * N, 0.0f);
  Tensor mask = Tensor::from(std::vector<double>(m.begin(), m.end()), {1, T, 1});
  Var constraint;
  if (guidance.defined()) {
    const std::int64_t F = guidance.shape()[1];
    Tensor c = guidance.clone().reshape({1, T, F});
    float* cp = c.data<float>();
    for (std::int64_t t = 0; t < T; ++t)
      if (m[t] == 0.0f) std::fill(cp + t * F, cp + (t + 1) * F, 0.0f);
    constraint = Var(c);
  }
  Generator noise_gen(seed);
  const Tensor noise = rand_normal({1, T, 1}, 0.0, 1.0, noise_gen);
  NoGradGuard no_grad;
  const Tensor fill = generator.forward(Var(masked), Var(mask), Var(noise), constraint).value();
  // Recomposed by copying, not by M ⊙ G + (1 − M) ⊙ X: the kept frames stay the input's bits.
  Tensor out = animation.clone();
  float* o = out.data<float>();
  const float* g = fill.data<float>();
  for (std::int64_t t = 0; t < T; ++t)
    if (m[t] != 0.0f) std::copy(g + t * N, g + (t + 1) * N, o + t * N);
  return out;
}

}  // namespace mograd
