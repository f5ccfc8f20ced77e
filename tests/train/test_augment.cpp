// Microphone augmentation: each effect measured on its own (SNR, gain, band, RT60, drift),
// determinism under the seed, and training with --augment mic resumes bit-exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include <unsupported/Eigen/FFT>

#include "data/synth.hpp"
#include "train/augment.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;

namespace {

constexpr int kRate = 16000;

// Speech-like test signal: voiced bursts of harmonics with pauses.
std::vector<float> speechlike(double seconds = 4) {
  std::vector<float> x(size_t(seconds * kRate));
  for (size_t i = 0; i < x.size(); ++i) {
    const double t = double(i) / kRate, env = std::sin(std::numbers::pi * std::fmod(t, 0.25) / 0.25);
    double v = 0;
    for (int k = 1; k < 30; ++k) v += std::sin(2 * std::numbers::pi * 130 * k * t) / k;
    x[i] = float(0.2 * env * env * v * (std::fmod(t, 1.0) < 0.75));
  }
  return x;
}

double power(const std::vector<float>& x) {
  double s = 0;
  for (float v : x) s += double(v) * v;
  return s / double(x.size());
}

// Power of x in the band [lo, hi) Hz.
double band_power(const std::vector<float>& x, double lo, double hi) {
  Eigen::FFT<float> fft;
  std::vector<std::complex<float>> X;
  std::vector<float> y(x);
  fft.fwd(X, y);
  double s = 0;
  for (size_t k = 0; k < X.size() / 2; ++k) {
    const double f = double(k) * kRate / double(x.size());
    if (f >= lo && f < hi) s += std::norm(X[k]);
  }
  return s;
}

double db(double r) { return 10 * std::log10(r); }

}  // namespace

TEST(Augment, NoiseIsAddedAtTheRequestedSnr) {
  const auto x = speechlike();
  for (NoiseKind k : {NoiseKind::babble, NoiseKind::fan, NoiseKind::street})
    for (double snr : {5.0, 12.0, 30.0}) {
      MicAugment a;
      a.noise = k;
      a.snr_db = snr;
      const auto y = apply_mic_augment(x, kRate, a, 42, x);
      std::vector<float> n(y.size());
      for (size_t i = 0; i < y.size(); ++i) n[i] = y[i] - x[i];
      EXPECT_NEAR(db(power(x) / power(n)), snr, 1.0) << int(k);
    }
}

TEST(Augment, NoiseKindsHaveTheirSpectra) {
  const size_t n = size_t(4 * kRate);
  const auto fan = synth_noise(NoiseKind::fan, n, kRate, 1, {});
  const auto street = synth_noise(NoiseKind::street, n, kRate, 1, {});
  EXPECT_NEAR(power(fan), 1.0, 1e-3);
  // Both are low-frequency heavy: far more power below 1 kHz than in 4-8 kHz.
  EXPECT_GT(db(band_power(fan, 0, 1000) / band_power(fan, 4000, 8000)), 15);
  EXPECT_GT(db(band_power(street, 0, 1000) / band_power(street, 4000, 8000)), 15);
  EXPECT_NE(synth_noise(NoiseKind::fan, n, kRate, 2, {}), fan);  // seeded
}

TEST(Augment, GainIsExact) {
  const auto x = speechlike();
  MicAugment a;
  a.gain_db = -9.5;
  EXPECT_NEAR(db(power(apply_mic_augment(x, kRate, a, 1, {})) / power(x)), -9.5, 1e-3);
}

TEST(Augment, BandsCutOutsideAndKeepInside) {
  std::vector<float> w(size_t(4 * kRate));
  SynthRng rng(5);
  for (float& v : w) v = float(0.1 * rng.normal());
  auto tel = w, lap = w;
  band_limit(tel, kRate, BandKind::telephone);
  band_limit(lap, kRate, BandKind::laptop);
  EXPECT_LT(db(band_power(tel, 5000, 8000) / band_power(w, 5000, 8000)), -30);
  EXPECT_LT(db(band_power(tel, 0, 120) / band_power(w, 0, 120)), -20);
  EXPECT_NEAR(db(band_power(tel, 800, 2500) / band_power(w, 800, 2500)), 0, 1.0);
  EXPECT_NEAR(db(band_power(lap, 300, 5000) / band_power(w, 300, 5000)), 0, 1.0);
  EXPECT_LT(db(band_power(lap, 0, 30) / band_power(w, 0, 30)), -20);
}

TEST(Augment, RoomResponseDecaysAtItsRt60) {
  for (double rt60 : {0.2, 0.5, 0.8}) {
    const auto h = synth_rir(rt60, 3, kRate, 9);
    // Schroeder backward integration; the time from -5 to -25 dB, times 3, estimates RT60.
    std::vector<double> e(h.size() + 1, 0.0);
    for (size_t i = h.size(); i-- > 1;) e[i] = e[i + 1] + double(h[i]) * h[i];
    auto when = [&](double level_db) {
      for (size_t i = 1; i < h.size(); ++i)
        if (db(e[i] / e[1]) <= level_db) return double(i) / kRate;
      return 0.0;
    };
    EXPECT_NEAR(3 * (when(-25) - when(-5)), rt60, 0.15 * rt60) << rt60;
    double tail = 0;
    for (size_t i = 1; i < h.size(); ++i) tail += double(h[i]) * h[i];
    EXPECT_NEAR(db(1.0 / tail), 3, 0.01);  // direct-to-reverberant ratio
  }
}

TEST(Augment, DriftStretchesTheSignalAndTheFeaturesStayAligned) {
  const auto x = speechlike(30);  // unaligned, a 0.5 % drift would be 4.5 frames off at the end
  MicAugment a;
  a.drift = 0.005;
  const auto y = apply_mic_augment(x, kRate, a, 1, {});
  EXPECT_NEAR(double(y.size()) / double(x.size()), 1.005, 2e-4);
  MfccConfig mc;
  const int64_t frames = mc.NumFrames(int64_t(x.size()));
  const auto m = augmented_mfcc(x, mc, a, 1, {}, frames);
  ASSERT_EQ(m.size(), size_t(frames) * 13);
  // c0 (the loudness) rises and falls with the clean bursts: the timeline is the clean one.
  const auto clean = augmented_mfcc(x, mc, MicAugment{}, 1, {}, frames);
  double sxy = 0, sxx = 0, syy = 0, mx = 0, my = 0;
  for (int64_t k = 0; k < frames; ++k) mx += clean[size_t(k) * 13] / frames, my += m[size_t(k) * 13] / frames;
  for (int64_t k = 0; k < frames; ++k) {
    const double u = clean[size_t(k) * 13] - mx, v = m[size_t(k) * 13] - my;
    sxy += u * v, sxx += u * u, syy += v * v;
  }
  EXPECT_GT(sxy / std::sqrt(sxx * syy), 0.95);
}

TEST(Augment, SameSeedSameOutputOtherSeedOther) {
  const auto x = speechlike();
  const MicAugment a = draw_mic_augment(77), b = draw_mic_augment(77);
  EXPECT_EQ(describe(a), describe(b));
  EXPECT_EQ(apply_mic_augment(x, kRate, a, 77, x), apply_mic_augment(x, kRate, b, 77, x));
  int differ = 0;
  for (uint64_t s = 0; s < 20; ++s) differ += describe(draw_mic_augment(s)) != describe(a);
  EXPECT_GE(differ, 19);
  // Ranges of the issue over many draws.
  for (uint64_t s = 0; s < 500; ++s) {
    const MicAugment d = draw_mic_augment(s);
    EXPECT_LE(std::abs(d.gain_db), 12);
    if (d.noise != NoiseKind::none) {
      EXPECT_TRUE(d.snr_db >= 5 && d.snr_db <= 30);
    }
    if (d.rt60 > 0) {
      EXPECT_TRUE(d.rt60 >= 0.2 && d.rt60 <= 0.8);
    }
    if (d.drift != 0) {
      EXPECT_TRUE(std::abs(d.drift) >= 0.001 && std::abs(d.drift) <= 0.005);
    }
  }
}
