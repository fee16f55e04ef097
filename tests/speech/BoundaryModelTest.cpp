#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "thead/base/Error.h"
#include "thead/speech/BoundaryModel.h"
#include "thead/speech/FrameAcoustics.h"

using namespace thead::core;

namespace {

/// The decoder's average miss in the made-up sentences below, and what a learned model must
/// bring it down to.
constexpr double kDecoderMiss = 0.020;
constexpr double kMaxRefinedError = 0.005;

/// Alternating stretches of a 200 Hz buzz with harmonics ("aa") and white noise ("s"), each
/// 80-160 ms, at 16 kHz: a sound whose phone boundaries are known to the sample.
struct MadeUp {
  AudioBuffer audio;
  Tier truth = Tier::intervalTier("phones");
};

MadeUp madeUp(unsigned seed, int phones) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> len(0.08, 0.16), uni(-1, 1);
  MadeUp m;
  double t = 0;
  for (int i = 0; i < phones; ++i) {
    const double d = len(rng);
    const bool voiced = i % 2 == 0;
    const int n0 = static_cast<int>(t * 16000), n1 = static_cast<int>((t + d) * 16000);
    for (int n = n0; n < n1; ++n) {
      double s = 0;
      if (voiced) {
        for (int h = 1; h <= 12; ++h) s += std::sin(2 * M_PI * 200 * h * n / 16000.0) / h;
        s *= 0.15;
      } else {
        s = 0.08 * uni(rng);
      }
      m.audio.samples.push_back(static_cast<float>(s));
    }
    m.truth.intervals.push_back({{Seconds(t), Seconds(n1 / 16000.0)}, voiced ? "aa" : "s"});
    t = n1 / 16000.0;
  }
  return m;
}

/// The truth with every boundary moved by +-kDecoderMiss (alternately): what a decoder gave.
Tier missed(const Tier& truth) {
  Tier d = truth;
  for (size_t k = 1; k < d.intervals.size(); ++k) {
    const Seconds t = d.intervals[k].range.begin + Seconds(k % 2 ? kDecoderMiss : -kDecoderMiss);
    d.intervals[k - 1].range.end = t;
    d.intervals[k].range.begin = t;
  }
  return d;
}

double meanError(const Tier& a, const Tier& b) {
  double sum = 0;
  for (size_t k = 1; k < a.intervals.size(); ++k)
    sum += std::abs((a.intervals[k].range.begin - b.intervals[k].range.begin).count());
  return sum / (a.intervals.size() - 1);
}

}  // namespace

TEST(BoundaryModel, LearnsToMoveMissedBoundariesBackToTheSpectralChange) {
  std::vector<BoundaryTrainingSentence> train;
  for (unsigned s = 0; s < 12; ++s) {
    MadeUp m = madeUp(s, 14);
    train.push_back({m.audio, missed(m.truth), m.truth, PhoneSet::Cmu, 1.0});
  }
  BoundaryTrainOptions o;
  o.hidden = 8;
  o.epochs = 60;
  o.batch = 16;  // few boundaries: more, smaller steps
  NullProgress progress;
  BoundaryTrainReport r = trainBoundaryModel(train, o, progress);
  EXPECT_EQ(r.outsideWindow, 0);
  EXPECT_EQ(r.examples, 12 * 13);
  // Sentences it has not seen.
  for (unsigned s = 100; s < 103; ++s) {
    MadeUp m = madeUp(s, 14);
    Tier decoded = missed(m.truth);
    EXPECT_NEAR(meanError(decoded, m.truth), kDecoderMiss, 1e-9);
    r.model.refine(decoded, boundaryCepstra(m.audio));
    EXPECT_LT(meanError(decoded, m.truth), kMaxRefinedError) << "sentence " << s;
    EXPECT_FALSE(decoded.intervals.empty());
    for (size_t k = 1; k < decoded.intervals.size(); ++k)
      EXPECT_EQ(decoded.intervals[k - 1].range.end, decoded.intervals[k].range.begin);
  }
  // Written and read back, it refines alike.
  BoundaryModel back = BoundaryModel::parse(r.model.serialize(), "round trip");
  MadeUp m = madeUp(7, 10);
  Tier a = missed(m.truth), b = a;
  BoundaryCepstra c = boundaryCepstra(m.audio);
  r.model.refine(a, c);
  back.refine(b, c);
  EXPECT_LT(meanError(a, b), 1e-4);
}

TEST(BoundaryModel, AModelWithoutHiddenUnitsLeavesBoundariesAlone) {
  BoundaryModel m;
  m.scale.fill(1.0f);
  ASSERT_TRUE(m.isValid());
  MadeUp s = madeUp(3, 8);
  Tier d = missed(s.truth);
  Tier before = d;
  m.refine(d, boundaryCepstra(s.audio));
  EXPECT_LT(meanError(d, before), 1e-12);
}

TEST(BoundaryModel, TheBuiltInModelsLoad) {
  for (SpeechKind kind : {SpeechKind::Recorded, SpeechKind::Synthetic}) {
    const BoundaryModel& m = BoundaryModel::builtin(kind);
    EXPECT_TRUE(m.isValid()) << speechKindName(kind);
    EXPECT_GT(m.hidden, 0) << speechKindName(kind);
  }
  EXPECT_NE(BoundaryModel::builtin(SpeechKind::Recorded).serialize(),
            BoundaryModel::builtin(SpeechKind::Synthetic).serialize());
  EXPECT_EQ(&BoundaryModel::builtin(), &BoundaryModel::builtin(SpeechKind::Recorded));  // the default
  EXPECT_EQ(speechKindFromName("synthetic"), SpeechKind::Synthetic);
  EXPECT_EQ(speechKindFromName(speechKindName(SpeechKind::Recorded)), SpeechKind::Recorded);
  EXPECT_FALSE(speechKindFromName("robot"));
}

TEST(BoundaryModel, BadFilesAreClearErrors) {
  BoundaryModel m;
  m.scale.fill(1.0f);
  const std::string good = m.serialize();
  EXPECT_NO_THROW(BoundaryModel::parse(good, "good"));
  auto message = [](const std::string& text) {
    try {
      BoundaryModel::parse(text, "model.txt");
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("version 1\n").find("unknown version"), std::string::npos) << message("version 1\n");
  EXPECT_NE(message("version 2\nfeatures 12\n").find("model.txt:2"), std::string::npos);
  EXPECT_NE(message("version 2\nhidden 2\nmean 1 2\n").find("expected"), std::string::npos);
  EXPECT_NE(message("version 2\nbogus 1\n").find("unknown key"), std::string::npos);
  EXPECT_NE(message("version 2\n").find("no mean"), std::string::npos);
  std::string nan = good;
  nan.replace(nan.find("scale 1"), 7, "scale x");
  EXPECT_NE(message(nan).find("not a number"), std::string::npos);
  EXPECT_THROW(trainBoundaryModel({}, BoundaryTrainOptions{}, *std::make_unique<NullProgress>()), DataError);
}

TEST(FrameAcoustics, DescribesTheSoundOfEachVideoFrame) {
  // One second at 44.1 kHz stereo: a soft 300 Hz tone, then the same ten times louder.
  AudioBuffer a;
  a.sampleRate = 44100, a.channels = 2;
  for (int i = 0; i < 44100; ++i) {
    const float v = (i < 22050 ? 0.02f : 0.2f) * static_cast<float>(std::sin(2 * M_PI * 300 * i / 44100.0));
    a.samples.push_back(v), a.samples.push_back(v);
  }
  std::vector<double> times;
  for (int f = 0; f < 30; ++f) times.push_back(f / 25.0);  // 25 fps; the last frames lie past the sound
  const FrameAcoustics s = frameAcoustics(a, times);
  ASSERT_EQ(s.frames.size(), times.size());
  // c0 is the log energy (sqrt(2/24) times the sum of the 24 mel bands' natural logs): 20 dB
  // louder is sqrt(48) ln(100) = 31.9 more, whatever the utterance's mean.
  EXPECT_NEAR(s.frames[20][0] - s.frames[4][0], std::sqrt(48.0) * std::log(100.0), 0.5);
  for (int k = 1; k < FrameAcoustics::kCoefficients; ++k)
    EXPECT_NEAR(s.frames[20][k], s.frames[4][k], 0.3) << k;  // the same timbre
  for (float x : s.frames[29]) EXPECT_EQ(x, 0.f);            // 1.16 s: no sound there
  // Too short for one window: zeros, no error.
  AudioBuffer tiny;
  tiny.samples.assign(100, 0.1f);
  const FrameAcoustics none = frameAcoustics(tiny, {0.0});
  ASSERT_EQ(none.frames.size(), 1u);
  for (float x : none.frames[0]) EXPECT_EQ(x, 0.f);
}
