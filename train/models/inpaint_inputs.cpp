#include "train/models/inpaint_inputs.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "train/face/visemes.h"

namespace mograd {

namespace {

// random_frame_mask's segments for samples of `real[b]` frames each, in windows of `frames`.
Tensor mask_within(const std::vector<std::int64_t>& real, std::int64_t frames, Generator& gen) {
  const auto batch = static_cast<std::int64_t>(real.size());
  Tensor mask = Tensor::zeros({batch, frames, 1});
  float* m = mask.data<float>();
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::int64_t n = real[static_cast<std::size_t>(b)];
    const std::uint64_t segments = 1 + gen.below(3);
    for (std::uint64_t s = 0; s < segments; ++s) {
      const double u = gen.uniform();
      const std::int64_t length = std::min<std::int64_t>(n, 1 + static_cast<std::int64_t>(u * u * n));
      const std::int64_t start = static_cast<std::int64_t>(gen.below(static_cast<std::uint64_t>(n - length + 1)));
      std::fill(m + b * frames + start, m + b * frames + start + length, 1.0f);
    }
  }
  return mask;
}

// Each sample's real frames (Batch::valid), T for all when no window is padded.
std::vector<std::int64_t> real_lengths(const Batch& batch) {
  const std::int64_t B = batch.clean.shape()[0], T = batch.clean.shape()[1];
  std::vector<std::int64_t> out(static_cast<std::size_t>(B), T);
  if (!batch.valid.defined()) return out;
  const float* v = batch.valid.data<float>();
  for (std::int64_t b = 0; b < B; ++b)
    out[static_cast<std::size_t>(b)] = static_cast<std::int64_t>(std::count(v + b * T, v + (b + 1) * T, 1.0f));
  return out;
}

}  // namespace

Tensor inpaint_noise(std::int64_t batch, std::int64_t frames, const Tensor& valid, Generator& gen) {
  const Tensor noise = rand_normal({batch, frames, 1}, 0.0, 1.0, gen);
  return valid.defined() ? mul(noise, valid) : noise;
}

Tensor random_frame_mask(std::int64_t batch, std::int64_t frames, Generator& gen) {
  return mask_within(std::vector<std::int64_t>(static_cast<std::size_t>(batch), frames), frames, gen);
}

Tensor random_frame_mask(const Batch& batch, Generator& gen) {
  return mask_within(real_lengths(batch), batch.clean.shape()[1], gen);
}

Tensor random_keyframes(const Tensor& mask, double fps, Generator& gen, double max_spacing_s) {
  const std::int64_t B = mask.shape()[0], T = mask.shape()[1];
  const double max_spacing = max_spacing_s * fps;
  auto spacing = [&] { return 1 + static_cast<std::int64_t>(gen.uniform() * max_spacing); };
  Tensor keys = Tensor::zeros({B, T, 1});
  const float* m = mask.data<float>();
  float* k = keys.data<float>();
  for (std::int64_t b = 0; b < B; ++b) {
    std::int64_t next = -1;  // the next keyframe inside the current erased run; −1 outside one
    for (std::int64_t t = 0; t < T; ++t) {
      if (m[b * T + t] == 0.0f) {
        next = -1;
        continue;
      }
      if (next < 0) next = t + static_cast<std::int64_t>(gen.below(static_cast<std::uint64_t>(spacing())));
      if (t == next) {
        k[b * T + t] = 1.0f;
        next = t + spacing();
      }
    }
  }
  return keys;
}

namespace {

Tensor one_hot_visemes(const Tensor& visemes) {
  const std::int64_t B = visemes.shape()[0], T = visemes.shape()[1];
  Tensor out = Tensor::zeros({B, T, kNumVisemes});
  const float* v = visemes.data<float>();
  float* o = out.data<float>();
  for (std::int64_t i = 0; i < B * T; ++i) {
    const int c = static_cast<int>(v[i]);
    if (c < 0 || c >= kNumVisemes) fail("[inpaint] viseme class {} outside 0..{}", c, kNumVisemes - 1);
    o[i * kNumVisemes + c] = 1.0f;
  }
  return out;
}

}  // namespace

InpaintInputs make_inpaint_inputs(InpaintGuide guide, const Batch& batch, const Tensor& mask, const DistanceMap& controls,
                                  double fps, Generator& gen) {
  const Tensor& clean = batch.clean;
  const std::int64_t B = clean.shape()[0], T = clean.shape()[1], N = clean.shape()[2];
  if (!(mask.shape() == Shape({B, T, 1})))
    fail("[inpaint] expected a mask [{}, {}, 1], got {}", B, T, mask.shape().str());
  InpaintInputs in;
  in.mask = mask;
  in.valid = batch.valid;
  in.masked = mul(clean, add_scalar(neg(mask), 1.0));
  in.noise = inpaint_noise(B, T, batch.valid, gen);  // drawn here: the keyframes' draws follow it
  const char* name = inpaint_guide_name(guide);
  switch (guide) {
    case InpaintGuide::none: break;
    case InpaintGuide::keyframes: {
      const Tensor keys = random_keyframes(mask, fps, gen);
      in.constraint = concat({mul(clean, keys), keys}, 2);
      break;
    }
    case InpaintGuide::noisy:
      if (!batch.noisy.defined()) fail("[inpaint] {} guidance needs sequences with a noisy track", name);
      in.constraint = mul(batch.noisy, mask);
      break;
    case InpaintGuide::visemes:
      if (!batch.visemes.defined()) fail("[inpaint] {} guidance needs sequences with visemes", name);
      in.constraint = mul(one_hot_visemes(batch.visemes), mask);
      break;
    case InpaintGuide::controls: {
      if (controls.num_distances() == 0 || controls.num_channels() != N)
        fail("[inpaint] {} guidance needs the rig's control distances over {} channels", name, N);
      in.constraint = mul(controls.relative(clean), mask);
      break;
    }
  }
  if (in.valid.defined()) {  // the neutral face on padding (see InpaintInputs); M is 0 there already
    if (!(sum_all(mul(mask, add_scalar(neg(in.valid), 1.0))).item() == 0.0))
      fail("[inpaint] the mask erases padded frames: gaps must lie inside the real frames");
    in.masked = mul(in.masked, in.valid);
  }
  return in;
}

}  // namespace mograd
