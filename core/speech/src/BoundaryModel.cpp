#include "thead/speech/BoundaryModel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include <opencv2/core.hpp>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/speech/AlignmentEvaluation.h"

namespace thead::core {

extern const std::string_view kBuiltinBoundaryModel;           // resources/speech/boundary-model.txt
extern const std::string_view kBuiltinSyntheticBoundaryModel;  // resources/speech/boundary-model-synthetic.txt

namespace {

constexpr int kRate = 16000;
constexpr int kHop = 40;      // 2.5 ms
constexpr int kWindow = 320;  // 20 ms
constexpr int kFft = 512;
constexpr int kMelBands = 24;
constexpr int kC = BoundaryCepstra::kCoefficients;
constexpr int kF = BoundaryModel::kFeatures;
constexpr std::array<int, BoundaryModel::kScales> kScaleFrames{2, 4, 8};
constexpr std::array<const char*, BoundaryModel::kClasses> kClassNames{"silence",   "vowel",     "stop",        "nasal",
                                                                       "fricative", "affricate", "liquid-glide"};
constexpr int kSilence = 0, kStop = 2;  // indices in kClassNames

using FeatureRow = std::array<float, kF>;

/// The features of a boundary at frame edge `edge` whose decoder position was t0.
FeatureRow features(const BoundaryCepstra& c, int edge, double t0, double priorSeconds) {
  FeatureRow f{};
  const int n = static_cast<int>(c.frames.size());
  for (int s = 0; s < BoundaryModel::kScales; ++s) {
    const int w = kScaleFrames[s];
    std::array<double, kC> d{};
    for (int k = 0; k < w; ++k) {
      const auto& l = c.frames[std::clamp(edge - 1 - k, 0, n - 1)];
      const auto& r = c.frames[std::clamp(edge + k, 0, n - 1)];
      for (int q = 0; q < kC; ++q) d[q] += r[q] - l[q];
    }
    double norm = 0;
    for (int q = 0; q < kC; ++q) {
      d[q] /= w;
      f[s * kC + q] = static_cast<float>(d[q]);
      norm += d[q] * d[q];
    }
    f[kC * BoundaryModel::kScales + s] = static_cast<float>(std::sqrt(norm));
  }
  // What the spectrum looks like on either side: 0-10 ms and 10-20 ms away.
  const int side = kC * BoundaryModel::kScales + BoundaryModel::kScales;
  for (int k = 0; k < 8; ++k) {
    const auto& l = c.frames[std::clamp(edge - 1 - k, 0, n - 1)];
    const auto& r = c.frames[std::clamp(edge + k, 0, n - 1)];
    const int far = k < 4 ? 0 : 2 * kC;
    for (int q = 0; q < kC; ++q) {
      f[side + far + q] += l[q] / 4;
      f[side + far + kC + q] += r[q] / 4;
    }
  }
  const double u = (c.timeOfEdge(edge) - t0) / priorSeconds;
  f[kF - 2] = static_cast<float>(u);
  f[kF - 1] = static_cast<float>(u * u);
  return f;
}

/// The candidate edges of boundary k of `phones`: within `search` of it, and leaving both
/// neighbouring phones at least minPhone long.
std::pair<int, int> candidateEdges(const BoundaryCepstra& c, const std::vector<LabelInterval>& iv, size_t k,
                                   double search, double minPhone) {
  const double t0 = iv[k].range.begin.count();
  const double lo = std::max(t0 - search, iv[k - 1].range.begin.count() + minPhone);
  const double hi = std::min(t0 + search, iv[k].range.end.count() - minPhone);
  int e0 = std::max(c.edgeAt(lo), 1), e1 = std::min(c.edgeAt(hi), static_cast<int>(c.frames.size()) - 1);
  if (c.timeOfEdge(e1) > hi) --e1;
  return {e0, e1};
}

struct Example {
  std::vector<FeatureRow> rows;  // normalized during training
  int before = 0, after = 0;     // classes
  std::vector<float> target;     // per candidate, sums to 1
  double weight = 1;
};

std::string joinFloats(const float* v, int n) {
  std::string s;
  char buf[32];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, i ? " %.6g" : "%.6g", v[i]);
    s += buf;
  }
  return s;
}

}  // namespace

int BoundaryCepstra::edgeAt(double seconds) const {
  const double e = std::ceil((seconds * kRate - kWindow / 2.0) / kHop - 1e-9);
  return static_cast<int>(std::clamp(e, 0.0, static_cast<double>(frames.size())));
}

double BoundaryCepstra::timeOfEdge(int edge) const { return (edge * kHop + kWindow / 2.0 - kHop / 2.0) / kRate; }

BoundaryCepstra boundaryCepstra(const AudioBuffer& audio) {
  THEAD_ASSERT(audio.sampleRate == kRate && audio.channels == 1, "boundary cepstra need 16 kHz mono audio");
  BoundaryCepstra c;
  const int64_t n = audio.frameCount();
  if (n < kWindow) return c;
  static const auto tables = [] {
    struct T {
      std::array<float, kWindow> hamming;
      std::vector<std::vector<std::pair<int, float>>> mel;  // per band: (bin, weight)
      std::array<std::array<float, kMelBands>, kC> dct;
    } t;
    for (int i = 0; i < kWindow; ++i)
      t.hamming[i] = static_cast<float>(0.54 - 0.46 * std::cos(2 * M_PI * i / (kWindow - 1)));
    auto mel = [](double hz) { return 2595 * std::log10(1 + hz / 700); };
    auto hz = [](double m) { return 700 * (std::pow(10, m / 2595) - 1); };
    std::array<double, kMelBands + 2> edge{};
    for (int b = 0; b < kMelBands + 2; ++b) edge[b] = hz(mel(100) + (mel(7600) - mel(100)) * b / (kMelBands + 1));
    t.mel.resize(kMelBands);
    for (int b = 0; b < kMelBands; ++b)
      for (int k = 1; k < kFft / 2; ++k) {
        double f = static_cast<double>(k) * kRate / kFft;
        double w =
            f < edge[b + 1] ? (f - edge[b]) / (edge[b + 1] - edge[b]) : (edge[b + 2] - f) / (edge[b + 2] - edge[b + 1]);
        if (w > 0) t.mel[b].push_back({k, static_cast<float>(w)});
      }
    for (int q = 0; q < kC; ++q)
      for (int b = 0; b < kMelBands; ++b)
        t.dct[q][b] = static_cast<float>(std::sqrt(2.0 / kMelBands) * std::cos(M_PI * q * (b + 0.5) / kMelBands));
    return t;
  }();
  cv::Mat in(1, kFft, CV_32F, cv::Scalar(0)), out;
  std::array<double, kC> sum{};
  for (int64_t start = 0; start + kWindow <= n; start += kHop) {
    float prev = start > 0 ? audio.samples[static_cast<size_t>(start - 1)] : 0.0f;
    for (int i = 0; i < kWindow; ++i) {
      float s = audio.samples[static_cast<size_t>(start + i)];
      in.at<float>(0, i) = (s - 0.97f * prev) * tables.hamming[i] * 32768.0f;
      prev = s;
    }
    cv::dft(in, out, cv::DFT_COMPLEX_OUTPUT);
    std::array<float, kMelBands> logMel{};
    for (int b = 0; b < kMelBands; ++b) {
      double e = 0;
      for (auto [k, w] : tables.mel[b]) {
        cv::Vec2f v = out.at<cv::Vec2f>(0, k);
        e += w * (v[0] * v[0] + v[1] * v[1]);
      }
      logMel[b] = static_cast<float>(std::log(e + 1.0));
    }
    std::array<float, kC> cep{};
    for (int q = 0; q < kC; ++q) {
      double v = 0;
      for (int b = 0; b < kMelBands; ++b) v += tables.dct[q][b] * logMel[b];
      cep[q] = static_cast<float>(v);
      sum[q] += v;
    }
    c.frames.push_back(cep);
  }
  for (auto& f : c.frames)
    for (int q = 0; q < kC; ++q) f[q] -= static_cast<float>(sum[q] / c.frames.size());
  return c;
}

int BoundaryModel::classOf(std::string_view label) {
  const std::string cls = phoneClass(label);
  for (int i = 0; i < kClasses; ++i)
    if (cls == kClassNames[i]) return i;
  return 1;  // phoneClass knows no other
}

bool BoundaryModel::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(searchSeconds > 0 && searchSeconds <= 0.2)) return fail("search_seconds must be in (0, 0.2]");
  if (!(priorSeconds > 0)) return fail("prior_seconds must be positive");
  if (!(minPhoneSeconds >= 0 && minPhoneSeconds < 0.05)) return fail("min_phone_seconds must be in [0, 0.05)");
  if (hidden < 0 || layer1.size() != static_cast<size_t>(hidden) * kInputs ||
      bias1.size() != static_cast<size_t>(hidden) || output.size() != static_cast<size_t>(hidden))
    return fail("the layers' sizes do not match the number of hidden units");
  for (float s : scale)
    if (!(s > 0)) return fail("feature scales must be positive");
  for (const auto* v : {&layer1, &bias1, &output})
    for (float w : *v)
      if (!std::isfinite(w)) return fail("weights must be finite");
  return true;
}

std::string_view speechKindName(SpeechKind kind) { return kind == SpeechKind::Synthetic ? "synthetic" : "recorded"; }

std::optional<SpeechKind> speechKindFromName(std::string_view name) {
  if (name == "recorded") return SpeechKind::Recorded;
  if (name == "synthetic") return SpeechKind::Synthetic;
  return std::nullopt;
}

const BoundaryModel& BoundaryModel::builtin(SpeechKind kind) {
  static const BoundaryModel recorded = parse(kBuiltinBoundaryModel, "resources/speech/boundary-model.txt");
  static const BoundaryModel synthetic =
      parse(kBuiltinSyntheticBoundaryModel, "resources/speech/boundary-model-synthetic.txt");
  return kind == SpeechKind::Synthetic ? synthetic : recorded;
}

std::string BoundaryModel::serialize() const {
  std::string s = "# thead boundary model: a scorer of candidate phone boundaries from the spectral change across\n";
  s += "# them (core/speech/include/thead/speech/BoundaryModel.h); written by `thead align-train`\n";
  char buf[160];
  std::snprintf(
      buf, sizeof buf,
      "version 2\nfeatures %d\ninputs %d\nsearch_seconds %.6g\nprior_seconds %.6g\nmin_phone_seconds %.6g\nhidden %d\n",
      kF, kInputs, searchSeconds, priorSeconds, minPhoneSeconds, hidden);
  s += buf;
  if (keepSilenceStop) s += "keep_silence_stop 1\n";
  s += "mean " + joinFloats(mean.data(), kF) + "\n";
  s += "scale " + joinFloats(scale.data(), kF) + "\n";
  for (int j = 0; j < hidden; ++j) s += "layer1 " + joinFloats(layer1.data() + j * kInputs, kInputs) + "\n";
  s += "bias1 " + joinFloats(bias1.data(), hidden) + "\n";
  s += "output " + joinFloats(output.data(), hidden) + "\n";
  return s;
}

BoundaryModel BoundaryModel::parse(std::string_view text, std::string_view source) {
  BoundaryModel m;
  m.scale.fill(0);
  bool haveMean = false, haveScale = false, haveVersion = false, haveHidden = false, haveBias = false,
       haveOutput = false;
  int lineNo = 0;
  for (std::string_view line : splitLines(text)) {
    ++lineNo;
    auto bad = [&](const std::string& why) {
      return DataError("boundary model: " + why, ErrorContext::atLine(std::string(source), lineNo));
    };
    std::vector<std::string_view> f = splitWhitespace(line);
    if (f.empty() || f[0].front() == '#') continue;
    auto number = [&](size_t i) {
      if (i >= f.size()) throw bad("missing value");
      std::optional<double> v = parseDouble(f[i]);
      if (!v) throw bad("not a number: " + std::string(f[i]));
      return *v;
    };
    auto values = [&](size_t count) {
      if (f.size() != count + 1) throw bad("expected " + std::to_string(count) + " values after " + std::string(f[0]));
      std::vector<float> v(count);
      for (size_t i = 0; i < count; ++i) v[i] = static_cast<float>(number(i + 1));
      return v;
    };
    auto needHidden = [&] {
      if (!haveHidden) throw bad("the hidden line must come before the layers");
    };
    if (f[0] == "version") {
      if (number(1) != 2) throw bad("unknown version " + std::string(f[1]) + " (this program reads version 2)");
      haveVersion = true;
    } else if (f[0] == "features") {
      if (number(1) != kF) throw bad("this program computes " + std::to_string(kF) + " features");
    } else if (f[0] == "inputs") {
      if (number(1) != kInputs) throw bad("this program's scorer has " + std::to_string(kInputs) + " inputs");
    } else if (f[0] == "search_seconds") {
      m.searchSeconds = number(1);
    } else if (f[0] == "prior_seconds") {
      m.priorSeconds = number(1);
    } else if (f[0] == "min_phone_seconds") {
      m.minPhoneSeconds = number(1);
    } else if (f[0] == "keep_silence_stop") {
      const double k = number(1);
      if (k != 0 && k != 1) throw bad("keep_silence_stop must be 0 or 1");
      m.keepSilenceStop = k == 1;
    } else if (f[0] == "hidden") {
      double h = number(1);
      if (h < 0 || h > 4096 || h != std::floor(h)) throw bad("hidden must be a whole number in [0, 4096]");
      m.hidden = static_cast<int>(h);
      haveHidden = true;
    } else if (f[0] == "mean") {
      auto v = values(kF);
      std::copy(v.begin(), v.end(), m.mean.begin());
      haveMean = true;
    } else if (f[0] == "scale") {
      auto v = values(kF);
      std::copy(v.begin(), v.end(), m.scale.begin());
      haveScale = true;
    } else if (f[0] == "layer1") {
      needHidden();
      auto v = values(kInputs);
      if (m.layer1.size() >= static_cast<size_t>(m.hidden) * kInputs) throw bad("more layer1 rows than hidden units");
      m.layer1.insert(m.layer1.end(), v.begin(), v.end());
    } else if (f[0] == "bias1") {
      needHidden();
      m.bias1 = values(m.hidden);
      haveBias = true;
    } else if (f[0] == "output") {
      needHidden();
      m.output = values(m.hidden);
      haveOutput = true;
    } else {
      throw bad("unknown key " + std::string(f[0]));
    }
  }
  auto incomplete = [&](const std::string& what) {
    return DataError("boundary model: " + what, ErrorContext::inFile(std::string(source)));
  };
  if (!haveVersion) throw incomplete("no version line");
  if (!haveMean || !haveScale) throw incomplete("no mean or scale line");
  if (!haveHidden || (m.hidden > 0 && (!haveBias || !haveOutput))) throw incomplete("the scorer's layers are missing");
  std::string why;
  if (!m.isValid(&why)) throw incomplete(why);
  return m;
}

namespace {

/// Scores candidates with a model whose class inputs are fixed: the hidden units' bias plus
/// the weights of the two classes' one-hot inputs.
struct Scorer {
  const BoundaryModel& m;
  std::vector<float> base, x, h;
  Scorer(const BoundaryModel& model, int before, int after) : m(model), base(model.hidden), x(kF), h(model.hidden) {
    for (int j = 0; j < m.hidden; ++j) {
      const float* w = m.layer1.data() + static_cast<size_t>(j) * BoundaryModel::kInputs;
      base[j] = m.bias1[j] + w[kF + before] + w[kF + BoundaryModel::kClasses + after];
    }
  }
  double score(const FeatureRow& f) {
    for (int d = 0; d < kF; ++d) x[d] = (f[d] - m.mean[d]) / m.scale[d];
    double s = 0;
    for (int j = 0; j < m.hidden; ++j) {
      const float* w = m.layer1.data() + static_cast<size_t>(j) * BoundaryModel::kInputs;
      float a = base[j];
      for (int d = 0; d < kF; ++d) a += w[d] * x[d];
      s += m.output[j] * std::tanh(a);
    }
    return s;
  }
};

}  // namespace

void BoundaryModel::refine(Tier& phones, const BoundaryCepstra& c) const {
  auto& iv = phones.intervals;
  if (iv.size() < 2 || c.frames.size() < 4 || hidden == 0) return;
  std::vector<double> moved(iv.size(), 0.0), score;
  for (size_t k = 1; k < iv.size(); ++k) {
    const double t0 = iv[k].range.begin.count();
    moved[k] = t0;
    const int before = classOf(iv[k - 1].text), after = classOf(iv[k].text);
    if (keepSilenceStop && before == kSilence && after == kStop) continue;
    auto [e0, e1] = candidateEdges(c, iv, k, searchSeconds, minPhoneSeconds);
    if (e1 < e0) continue;
    Scorer scorer(*this, before, after);
    score.clear();
    double best = -1e300;
    for (int e = e0; e <= e1; ++e) {
      score.push_back(scorer.score(features(c, e, t0, priorSeconds)));
      best = std::max(best, score.back());
    }
    double z = 0, t = 0;
    for (int e = e0; e <= e1; ++e) {
      double p = std::exp(score[e - e0] - best);
      z += p;
      t += p * c.timeOfEdge(e);
    }
    moved[k] = t / z;
  }
  // Apply in order, keeping every phone at least minPhone long.
  for (size_t k = 1; k < iv.size(); ++k) {
    double lo = iv[k - 1].range.begin.count() + minPhoneSeconds;
    double hi = iv[k].range.end.count() - minPhoneSeconds;
    if (lo > hi) continue;
    double t = std::clamp(moved[k], lo, hi);
    iv[k - 1].range.end = Seconds(t);
    iv[k].range.begin = Seconds(t);
  }
}

bool BoundaryTrainOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(searchSeconds > 0 && searchSeconds <= 0.2)) return fail("the search window must be in (0, 0.2] s");
  if (!(priorSeconds > 0)) return fail("the prior scale must be positive");
  if (hidden < 1 || hidden > 4096) return fail("hidden units must be in [1, 4096]");
  if (!(l2 >= 0)) return fail("the weight decay must not be negative");
  if (epochs < 1 || batch < 1) return fail("at least one epoch and one boundary a step");
  if (!(learningRate > 0)) return fail("the learning rate must be positive");
  return true;
}

namespace {

/// The training examples: every decoded boundary matched to a reference one within the search
/// window, its candidates' features and a soft target (a Gaussian of one grid step about the
/// reference). False when cancelled.
bool collectExamples(const std::vector<BoundaryTrainingSentence>& sentences, const BoundaryTrainOptions& o,
                     const BoundaryModel& m, ProgressSink& progress, std::vector<Example>& examples,
                     BoundaryTrainReport& result) {
  const double sigma = BoundaryCepstra::kStepSeconds;  // soft target: a Gaussian of one step
  for (size_t si = 0; si < sentences.size(); ++si) {
    if (progress.cancelRequested()) return false;
    progress.report(0.2 * si / sentences.size(), "features");
    const BoundaryTrainingSentence& s = sentences[si];
    BoundaryCepstra c = boundaryCepstra(s.audio);
    if (c.frames.size() < 4) continue;
    const auto& iv = s.decoded.intervals;
    for (auto [k, ref] : matchedBoundaries(s.reference, s.referenceSet, s.decoded, PhoneSet::Cmu)) {
      const double t0 = iv[k].range.begin.count();
      auto [e0, e1] = candidateEdges(c, iv, k, o.searchSeconds, m.minPhoneSeconds);
      if (e1 < e0) continue;
      if (std::abs(ref - t0) > o.searchSeconds || ref < c.timeOfEdge(e0) - sigma || ref > c.timeOfEdge(e1) + sigma) {
        ++result.outsideWindow;
        continue;
      }
      Example ex;
      ex.before = BoundaryModel::classOf(iv[k - 1].text);
      ex.after = BoundaryModel::classOf(iv[k].text);
      ex.weight = s.weight;
      double z = 0;
      for (int e = e0; e <= e1; ++e) {
        ex.rows.push_back(features(c, e, t0, o.priorSeconds));
        double d = (c.timeOfEdge(e) - ref) / sigma;
        ex.target.push_back(static_cast<float>(std::exp(-0.5 * d * d)));
        z += ex.target.back();
      }
      for (float& t : ex.target) t = static_cast<float>(t / z);
      examples.push_back(std::move(ex));
    }
  }
  return true;
}

/// The features standardized over all examples (the model keeps the mean and scale).
void normalizeFeatures(std::vector<Example>& examples, BoundaryModel& m) {
  std::array<double, kF> sum{}, sq{};
  size_t rows = 0;
  for (const auto& ex : examples)
    for (const auto& r : ex.rows) {
      for (int d = 0; d < kF; ++d) {
        sum[d] += r[d];
        sq[d] += static_cast<double>(r[d]) * r[d];
      }
      ++rows;
    }
  for (int d = 0; d < kF; ++d) {
    m.mean[d] = static_cast<float>(sum[d] / rows);
    m.scale[d] = static_cast<float>(std::sqrt(std::max(sq[d] / rows - m.mean[d] * m.mean[d], 1e-12)));
  }
  for (auto& ex : examples)
    for (auto& r : ex.rows)
      for (int d = 0; d < kF; ++d) r[d] = (r[d] - m.mean[d]) / m.scale[d];
}

/// The network's parameters during training (layer1 H x kInputs, bias1 H, output H) and the
/// buffers of one example's forward and backward pass.
struct Network {
  static constexpr int kI = BoundaryModel::kInputs;
  int H;
  std::vector<float> params;
  std::vector<float> hid, base;
  std::vector<double> s;

  Network(int hidden, std::mt19937& rng)
      : H(hidden), params(static_cast<size_t>(hidden) * kI + 2 * hidden), base(hidden) {
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (int i = 0; i < H * kI; ++i) params[i] = normal(rng) / std::sqrt(static_cast<float>(kI));
    for (int j = 0; j < H; ++j) params[H * kI + H + j] = 0.1f * normal(rng);
  }
  bool isBias(size_t i) const { return i >= static_cast<size_t>(H) * kI && i < static_cast<size_t>(H) * kI + H; }

  /// Adds one example's gradient of the weighted negative log-likelihood to grad and its loss to
  /// loss.
  void accumulate(const Example& ex, std::vector<double>& grad, double& loss) {
    const float* W = params.data();
    const float* B = W + static_cast<size_t>(H) * kI;
    const float* V = B + H;
    const size_t n = ex.rows.size();
    for (int j = 0; j < H; ++j)
      base[j] = B[j] + W[j * kI + kF + ex.before] + W[j * kI + kF + BoundaryModel::kClasses + ex.after];
    hid.assign(n * H, 0.0f);
    s.assign(n, 0.0);
    double best = -1e300;
    for (size_t k = 0; k < n; ++k) {
      const float* x = ex.rows[k].data();
      for (int j = 0; j < H; ++j) {
        const float* w = W + j * kI;
        float a = base[j];
        for (int d = 0; d < kF; ++d) a += w[d] * x[d];
        hid[k * H + j] = std::tanh(a);
        s[k] += V[j] * hid[k * H + j];
      }
      best = std::max(best, s[k]);
    }
    double z = 0;
    for (double& v : s) z += (v = std::exp(v - best));
    for (size_t k = 0; k < n; ++k) {
      const double p = s[k] / z;
      if (ex.target[k] > 0) loss -= ex.weight * ex.target[k] * std::log(std::max(p, 1e-300));
      const double delta = ex.weight * (p - ex.target[k]);
      if (delta == 0) continue;
      const float* x = ex.rows[k].data();
      for (int j = 0; j < H; ++j) {
        const double h = hid[k * H + j];
        grad[H * kI + H + j] += delta * h;
        const double g = delta * V[j] * (1 - h * h);
        double* gw = grad.data() + j * kI;
        for (int d = 0; d < kF; ++d) gw[d] += g * x[d];
        gw[kF + ex.before] += g;
        gw[kF + BoundaryModel::kClasses + ex.after] += g;
        grad[H * kI + j] += g;
      }
    }
  }
};

/// Adam's moments of the parameters (Kingma and Ba), with weight decay on all but the biases.
struct Adam {
  static constexpr double b1 = 0.9, b2 = 0.999;
  std::vector<double> mom, var;
  long step = 0;

  explicit Adam(size_t n) : mom(n, 0.0), var(n, 0.0) {}
  void update(Network& net, const std::vector<double>& grad, double batchWeight, const BoundaryTrainOptions& o) {
    ++step;
    const double c1 = 1 - std::pow(b1, step), c2 = 1 - std::pow(b2, step);
    for (size_t i = 0; i < net.params.size(); ++i) {
      double g = grad[i] / batchWeight + (net.isBias(i) ? 0.0 : o.l2 * net.params[i]);
      mom[i] = b1 * mom[i] + (1 - b1) * g;
      var[i] = b2 * var[i] + (1 - b2) * g * g;
      const double mh = mom[i] / c1, vh = var[i] / c2;
      net.params[i] -= static_cast<float>(o.learningRate * mh / (std::sqrt(vh) + 1e-8));
    }
  }
};

}  // namespace

BoundaryTrainReport trainBoundaryModel(const std::vector<BoundaryTrainingSentence>& sentences,
                                       const BoundaryTrainOptions& o, ProgressSink& progress) {
  std::string why;
  THEAD_ASSERT(o.isValid(&why), "invalid BoundaryTrainOptions");
  BoundaryTrainReport result;
  BoundaryModel& m = result.model;
  m.searchSeconds = o.searchSeconds;
  m.keepSilenceStop = o.keepSilenceStop;
  m.priorSeconds = o.priorSeconds;
  std::vector<Example> examples;
  if (!collectExamples(sentences, o, m, progress, examples, result)) {
    result.cancelled = true;
    return result;
  }
  if (examples.empty()) throw DataError("boundary training: no sentence gave a boundary within the search window");
  result.examples = static_cast<int>(examples.size());
  normalizeFeatures(examples, m);

  // Minibatch Adam on the negative log-likelihood of the soft targets plus weight decay.
  std::mt19937 rng(o.seed);
  Network net(o.hidden, rng);
  Adam adam(net.params.size());
  std::vector<double> grad(net.params.size());
  std::vector<size_t> order(examples.size());
  std::iota(order.begin(), order.end(), 0);
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    if (progress.cancelRequested()) {
      result.cancelled = true;
      return result;
    }
    progress.report(0.2 + 0.8 * epoch / o.epochs, "training");
    std::shuffle(order.begin(), order.end(), rng);
    double epochLoss = 0, epochWeight = 0;
    for (size_t first = 0; first < order.size(); first += o.batch) {
      const size_t last = std::min(order.size(), first + o.batch);
      std::fill(grad.begin(), grad.end(), 0.0);
      double batchWeight = 0;
      for (size_t bi = first; bi < last; ++bi) {
        const Example& ex = examples[order[bi]];
        net.accumulate(ex, grad, epochLoss);
        batchWeight += ex.weight;
      }
      epochWeight += batchWeight;
      adam.update(net, grad, batchWeight, o);
    }
    result.finalLoss = epochLoss / epochWeight;
  }
  const int H = net.H;
  constexpr int kI = Network::kI;
  m.hidden = H;
  m.layer1.assign(net.params.begin(), net.params.begin() + static_cast<long>(H) * kI);
  m.bias1.assign(net.params.begin() + static_cast<long>(H) * kI, net.params.begin() + static_cast<long>(H) * kI + H);
  m.output.assign(net.params.begin() + static_cast<long>(H) * kI + H, net.params.end());
  progress.report(1.0, "trained");
  return result;
}

}  // namespace thead::core
