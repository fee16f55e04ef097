#include "BoundaryRefiner.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <opencv2/core.hpp>

#include "thead/phonetics/Phoneme.h"

namespace thead::core::detail {
namespace {

constexpr double kStep = 0.0025;  // feature frames every 2.5 ms
constexpr int kWindow = 256;      // 16 ms at 16 kHz
constexpr int kBands = 20;

bool isStop(std::string l) {
  for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return l == "p" || l == "b" || l == "t" || l == "d" || l == "k" || l == "g" || l == "ch" || l == "jh" || l == "q";
}

struct Features {
  std::vector<double> energyDb;                  // per frame
  std::vector<std::array<float, kBands>> bands;  // log band energies per frame
  double timeOf(size_t i) const { return i * kStep + kWindow / 2 / 16000.0; }
  size_t frameAt(double t) const {
    double f = (t - kWindow / 2 / 16000.0) / kStep;
    return static_cast<size_t>(std::clamp(f, 0.0, static_cast<double>(energyDb.size() - 1)));
  }
};

Features analyze(const AudioBuffer& a) {
  Features f;
  const int hop = static_cast<int>(kStep * a.sampleRate);
  const int64_t n = a.frameCount();
  std::vector<float> window(kWindow);
  for (int i = 0; i < kWindow; ++i) window[i] = 0.5f - 0.5f * std::cos(2 * M_PI * i / (kWindow - 1));
  // Band edges on a mel-like scale from 100 Hz to 7 kHz.
  std::array<int, kBands + 1> edge{};
  auto mel = [](double hz) { return 2595 * std::log10(1 + hz / 700); };
  auto hz = [](double m) { return 700 * (std::pow(10, m / 2595) - 1); };
  for (int b = 0; b <= kBands; ++b) {
    double m = mel(100) + (mel(7000) - mel(100)) * b / kBands;
    edge[b] = std::clamp(static_cast<int>(hz(m) / a.sampleRate * kWindow), 1, kWindow / 2);
  }
  cv::Mat in(1, kWindow, CV_32F), out;
  for (int64_t start = 0; start + kWindow <= n; start += hop) {
    double e = 0;
    for (int i = 0; i < kWindow; ++i) {
      float s = a.samples[static_cast<size_t>(start + i)];
      e += s * s;
      in.at<float>(0, i) = s * window[i];
    }
    f.energyDb.push_back(10 * std::log10(e / kWindow + 1e-10));
    cv::dft(in, out, cv::DFT_COMPLEX_OUTPUT);
    std::array<float, kBands> bands{};
    for (int b = 0; b < kBands; ++b) {
      double sum = 0;
      for (int k = edge[b]; k < std::max(edge[b] + 1, edge[b + 1]); ++k) {
        cv::Vec2f c = out.at<cv::Vec2f>(0, k);
        sum += c[0] * c[0] + c[1] * c[1];
      }
      bands[b] = static_cast<float>(std::log(sum + 1e-8));
    }
    f.bands.push_back(bands);
  }
  return f;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(p * (v.size() - 1)), v.end());
  return v[static_cast<size_t>(p * (v.size() - 1))];
}

/// Distance between the mean spectra of the 3 frames before and after frame i.
double spectralChange(const Features& f, size_t i) {
  const size_t w = 3;
  if (i < w || i + w > f.bands.size()) return 0;
  double d = 0;
  for (int b = 0; b < kBands; ++b) {
    double l = 0, r = 0;
    for (size_t k = 0; k < w; ++k) {
      l += f.bands[i - 1 - k][b];
      r += f.bands[i + k][b];
    }
    d += (l - r) * (l - r) / (w * w);
  }
  return std::sqrt(d);
}

}  // namespace

void refineBoundaries(Tier& phones, const AudioBuffer& audio, const RefineOptions& o) {
  auto& iv = phones.intervals;
  if (iv.size() < 2) return;
  Features f = analyze(audio);
  if (f.energyDb.size() < 10) return;
  const double floor = percentile(f.energyDb, 0.05), speech = percentile(f.energyDb, 0.90);
  const double threshold = floor + 0.45 * (speech - floor);  // tuned on TTS audio (known truth)
  auto loud = [&](size_t i) { return f.energyDb[i] > threshold; };
  const size_t hold = static_cast<size_t>(0.015 / kStep);  // the new state must last 15 ms

  for (size_t k = 1; k < iv.size(); ++k) {
    LabelInterval& a = iv[k - 1];
    LabelInterval& b = iv[k];
    double t = b.range.begin.count();
    double lo = a.range.begin.count() + o.minPhone, hi = b.range.end.count() - o.minPhone;
    if (lo >= hi) continue;
    bool aSil = a.text == "sil" || a.text == "SIL", bSil = b.text == "sil" || b.text == "SIL";
    bool toSil = bSil && !aSil, fromSil = aSil && !bSil;
    double best = t;
    if ((toSil || fromSil) && o.silence) {
      if (fromSil && isStop(b.text)) continue;  // the closure is silent: leave it to the decoder
      size_t i0 = f.frameAt(std::max(lo, t - o.silenceSearch)), i1 = f.frameAt(std::min(hi, t + o.silenceSearch));
      // The crossing nearest to the decoder's boundary where the new state holds.
      double bestDist = 1e9;
      for (size_t i = i0 + 1; i <= i1 && i + hold < f.energyDb.size(); ++i) {
        bool crossing = toSil ? (loud(i - 1) && !loud(i)) : (!loud(i - 1) && loud(i));
        if (!crossing) continue;
        bool holds = true;
        for (size_t j = i; j < i + hold && holds; ++j) holds = toSil ? !loud(j) : loud(j);
        if (!holds) continue;
        double ti = f.timeOf(i) - kStep / 2;
        if (std::abs(ti - t) < bestDist) {
          bestDist = std::abs(ti - t);
          best = ti;
        }
      }
    } else if (!toSil && !fromSil && o.spectral) {
      size_t i0 = f.frameAt(std::max(lo, t - o.spectralSearch)), i1 = f.frameAt(std::min(hi, t + o.spectralSearch));
      double bestScore = -1e9;
      for (size_t i = i0; i <= i1; ++i) {
        double ti = f.timeOf(i) - kStep / 2;
        double prior = (ti - t) / o.spectralSearch;
        double score = spectralChange(f, i) - 0.5 * prior * prior;
        if (score > bestScore) {
          bestScore = score;
          best = ti;
        }
      }
    }
    best = std::clamp(best, lo, hi);
    a.range.end = Seconds(best);
    b.range.begin = Seconds(best);
  }
}

}  // namespace thead::core::detail
