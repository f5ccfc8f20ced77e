#include "audio/onsets.hpp"

#include <algorithm>
#include <cmath>

#include "transgesture/error.hpp"

namespace transgesture {

void OnsetConfig::Validate() const {
  if (pre_max < 0 || post_max < 0 || pre_avg < 0 || post_avg < 0 || wait < 0)
    fail("OnsetConfig", "window sizes must be >= 0");
  if (!(delta >= 0) || !std::isfinite(delta)) fail("OnsetConfig.delta", "must be a number >= 0");
  if (!(top_db > 0)) fail("OnsetConfig.top_db", "must be positive");
  if (!(min_strength >= 0)) fail("OnsetConfig.min_strength", "must be >= 0");
}

std::vector<double> spectral_flux(const std::vector<float>& s, int bands, double top_db) {
  if (bands < 1 || s.size() % static_cast<size_t>(bands) != 0) fail("spectral_flux", "rows do not fit the band count");
  const size_t frames = s.size() / static_cast<size_t>(bands);
  std::vector<double> env(frames, 0.0);
  if (frames == 0) return env;
  const double floor = *std::max_element(s.begin(), s.end()) - top_db;
  auto at = [&](size_t t, int b) { return std::max(floor, static_cast<double>(s[t * bands + b])); };
  for (size_t t = 1; t < frames; ++t) {
    double sum = 0;
    for (int b = 0; b < bands; ++b) sum += std::max(0.0, at(t, b) - at(t - 1, b));
    env[t] = sum / bands;
  }
  return env;
}

std::vector<int64_t> pick_onsets(const std::vector<double>& env0, const OnsetConfig& c) {
  c.Validate();
  std::vector<int64_t> out;
  const int64_t n = static_cast<int64_t>(env0.size());
  if (n == 0) return out;
  const auto [lo, hi] = std::minmax_element(env0.begin(), env0.end());
  if (!(*hi > *lo)) return out;  // flat: no onsets
  std::vector<double> env(env0.size());
  for (int64_t t = 0; t < n; ++t) env[t] = (env0[t] - *lo) / (*hi - *lo);
  int64_t last = -1 - c.wait;
  for (int64_t t = 0; t < n; ++t) {
    const int64_t a = std::max<int64_t>(0, t - c.pre_max), b = std::min(n - 1, t + c.post_max);
    if (env[t] < *std::max_element(env.begin() + a, env.begin() + b + 1)) continue;
    const int64_t a2 = std::max<int64_t>(0, t - c.pre_avg), b2 = std::min(n - 1, t + c.post_avg);
    double mean = 0;
    for (int64_t k = a2; k <= b2; ++k) mean += env[k];
    mean /= static_cast<double>(b2 - a2 + 1);
    if (env[t] < mean + c.delta || env0[t] < c.min_strength || t - last <= c.wait) continue;
    out.push_back(t);
    last = t;
  }
  return out;
}

std::vector<int64_t> detect_onsets(const Audio& audio, const MfccConfig& mfcc, const OnsetConfig& config) {
  const std::vector<float> log_mel = compute_log_mel(audio, mfcc);
  std::vector<double> env = spectral_flux(log_mel, mfcc.n_mels, config.top_db);
  // Frames whose window reaches past the end see reflected samples: a spectral change that is
  // padding, not sound.
  const double n = audio.sample_rate > 0 ? static_cast<double>(audio.samples.size()) * mfcc.sample_rate / audio.sample_rate : 0;
  for (size_t k = 0; k < env.size(); ++k)
    if (static_cast<double>(mfcc.FrameCentre(static_cast<int64_t>(k)) + mfcc.n_fft / 2) > n) env[k] = 0;
  return pick_onsets(env, config);
}

}  // namespace transgesture
