#include "train/eval/realism_figure.h"

#include <algorithm>
#include <cmath>

namespace mograd {
namespace {

// An empirical CDF as a step-free polyline through (sorted value, rank share), thinned to
// at most ~200 points.
svg::Series cdf(const std::string& name, std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  std::sort(v.begin(), v.end());
  svg::Series s{name, {}, {}};
  const std::size_t stride = std::max<std::size_t>(1, v.size() / 200);
  for (std::size_t i = 0; i < v.size(); i += stride) {
    s.x.push_back(v[i]);
    s.y.push_back(static_cast<double>(i + 1) / static_cast<double>(v.size()));
  }
  if (!v.empty() && s.x.back() != v.back()) s.x.push_back(v.back()), s.y.push_back(1.0);
  return s;
}

// log10 of a spectrum normalised to sum 1; empty for a channel that does not move.
bool normalised_log_spectrum(const Spectrum& sp, std::vector<double>& hz, std::vector<double>& logp) {
  double total = 0;
  for (double p : sp.power) total += p;
  if (sp.hz.empty() || total <= 0) return false;
  hz.clear(), logp.clear();
  for (std::size_t k = 0; k < sp.hz.size(); ++k) {
    hz.push_back(std::log10(sp.hz[k]));
    logp.push_back(sp.power[k] > 0 ? std::log10(sp.power[k] / total) : std::nan(""));
  }
  return true;
}

std::int64_t index_in(const MotionSet& set, const std::string& name) {
  auto it = std::find(set.channels.begin(), set.channels.end(), name);
  return it == set.channels.end() ? -1 : it - set.channels.begin();
}

}  // namespace

svg::Figure realism_figure(const std::vector<NamedMotion>& sets, const std::vector<std::string>& spectral_channels,
                           const std::string& title) {
  svg::Figure fig;
  fig.title = title;
  fig.panels.reserve(4);  // the references below stay valid
  auto panel = [&](const char* name, const char* x, const char* y) -> svg::Panel& {
    svg::Panel& p = fig.panels.emplace_back();
    p.title = name, p.x_label = x, p.y_label = y;
    return p;
  };
  svg::Panel& speed = panel("jawOpen speed", "speed (weight per second)", "share of frames");
  svg::Panel& depth = panel("blink depth (peak of eyeBlink above 0.5)", "peak", "share of blinks");
  svg::Panel& jaw = panel("jawOpen power spectrum (normalised)", "log10 Hz", "log10 power");
  svg::Panel& all = panel("median normalised spectrum over the channels the real takes move", "log10 Hz", "log10 power");
  double fastest = 0;
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const MotionSet& set = *sets[i].set;
    const int colour = static_cast<int>(i);
    svg::Series s = cdf(sets[i].name, speeds_of(set, "jawOpen"));
    s.colour = colour;
    if (!s.x.empty()) fastest = std::max(fastest, s.x[s.x.size() * 99 / 100]);  // the CDF's x is sorted
    speed.series.push_back(std::move(s));
    std::vector<double> peaks;
    for (const Blink& b : blinks_of(set)) peaks.push_back(b.depth);
    svg::Series d = cdf(sets[i].name, peaks);
    d.colour = colour;
    depth.series.push_back(std::move(d));
    svg::Series j{sets[i].name, {}, {}};
    j.colour = colour;
    if (const std::int64_t c = index_in(set, "jawOpen"); c >= 0) normalised_log_spectrum(channel_spectrum(set, c), j.x, j.y);
    jaw.series.push_back(std::move(j));
    // The median, bin by bin, of the channels' normalised log spectra.
    std::vector<std::vector<double>> per_bin;
    std::vector<double> hz, logp;
    for (const std::string& name : spectral_channels) {
      const std::int64_t c = index_in(set, name);
      if (c < 0 || !normalised_log_spectrum(channel_spectrum(set, c), hz, logp)) continue;
      per_bin.resize(logp.size());
      for (std::size_t k = 0; k < logp.size(); ++k)
        if (std::isfinite(logp[k])) per_bin[k].push_back(logp[k]);
    }
    svg::Series m{sets[i].name, {}, {}};
    m.colour = colour;
    for (std::size_t k = 0; k < per_bin.size(); ++k) {
      if (per_bin[k].empty()) continue;
      std::nth_element(per_bin[k].begin(), per_bin[k].begin() + per_bin[k].size() / 2, per_bin[k].end());
      m.x.push_back(hz[k]);
      m.y.push_back(per_bin[k][per_bin[k].size() / 2]);
    }
    all.series.push_back(std::move(m));
  }
  // Speeds have a long tail: the axis stops at the fastest set's 99th percentile.
  if (fastest > 0) speed.x_min = 0.0, speed.x_max = fastest;
  return fig;
}

}  // namespace mograd
