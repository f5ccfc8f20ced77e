// Audio onsets for beat consistency: spectral flux over the MFCC front end's dB mel spectrum
// (compute_log_mel, exact fps framing) and librosa-style peak picking (onset_detect's rules).
//   env[t] = mean over bands of max(0, S[t] − S[t−1]), S = dB mel floored at (clip max − 80 dB);
//   env is normalised to [0, 1]; t is an onset when env[t] is the maximum of
//   env[t − pre_max .. t + post_max], env[t] >= mean(env[t − pre_avg .. t + post_avg]) + delta,
//   env0[t] >= min_strength (dB, before normalising), and at least `wait` frames have passed
//   since the previous onset.
#pragma once
#include <cstdint>
#include <vector>

#include "transgesture/audio.hpp"
#include "transgesture/mfcc.hpp"

namespace transgesture {

struct OnsetConfig {
  int pre_max = 1, post_max = 1;  // frames (about librosa's 30 ms at 30 fps)
  int pre_avg = 3, post_avg = 3;  // frames (librosa: 100 ms)
  double delta = 0.07;            // above the local mean, on the [0, 1] envelope
  int wait = 1;                   // frames between onsets
  double top_db = 80.0;           // floor below the clip's maximum
  double min_strength = 2.0;      // dB: weaker flux is never an onset (the normalisation to
                                  // [0, 1] would otherwise turn a steady sound's ripple into beats)
  void Validate() const;
};

// Onset strength envelope of dB mel rows [frames, bands]; env[0] = 0.
std::vector<double> spectral_flux(const std::vector<float>& log_mel, int bands, double top_db);
// Onset frames of an envelope (indices into env), ascending.
std::vector<int64_t> pick_onsets(const std::vector<double>& env, const OnsetConfig& config);
// Onset frames of a clip at mfcc.fps (exact fps framing: frame k is at time k / fps). Frames
// whose window reaches past the end of the clip (reflect padding) are never onsets.
std::vector<int64_t> detect_onsets(const Audio& audio, const MfccConfig& mfcc, const OnsetConfig& config = {});

}  // namespace transgesture
