#include <cmath>

#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/phonetics/Phoneme.h"
#include "thead/speech/Tts.h"

using namespace thead::core;

namespace {
double rms(const AudioBuffer& a, Seconds from, Seconds to) {
  int64_t b = std::max<int64_t>(0, a.sampleAt(from)), e = std::min(a.sampleAt(to), a.frameCount());
  double s = 0;
  for (int64_t i = b; i < e; ++i) s += a.samples[i] * a.samples[i];
  return std::sqrt(s / std::max<int64_t>(1, e - b));
}
std::vector<std::string> labels(const Tier& t) {
  std::vector<std::string> out;
  for (const auto& iv : t.intervals) out.push_back(iv.text);
  return out;
}
/// One audio sample at 16 kHz: how closely the timeline and the WAV must agree.
constexpr double kOneSample = 1.0 / 16000;
}  // namespace

class TtsVoices : public ::testing::TestWithParam<TtsVoice> {};

TEST_P(TtsVoices, AudioAndTimelineAgree) {
  TtsOptions o;
  o.voice = GetParam();
  TtsResult r = synthesize("The boy enjoyed a good job.", o);
  EXPECT_EQ(r.audio.sampleRate, 16000);
  ASSERT_NE(r.timeline.phones(), nullptr);
  const Tier& ph = *r.timeline.phones();
  EXPECT_NEAR(ph.intervals.back().range.end.count(), r.audio.duration().count(), kOneSample);
  EXPECT_NEAR(r.timeline.extent.end.count(), r.audio.duration().count(), kOneSample);
  EXPECT_EQ(ph.intervals.front().text, "sil");
  for (const auto& iv : ph.intervals) EXPECT_TRUE(phonemeFromName(iv.text)) << iv.text;
  EXPECT_EQ(labels(*r.timeline.words()), (std::vector<std::string>{"the", "boy", "enjoyed", "a", "good", "job"}));
  // Speech where the words are, silence at the start.
  const auto& boy = r.timeline.words()->intervals[1];
  EXPECT_GT(rms(r.audio, boy.range.begin, boy.range.end), 10 * rms(r.audio, Seconds(0), Seconds(0.1)) + 1e-4);
  EXPECT_FALSE(r.timeline.problem());
}

INSTANTIATE_TEST_SUITE_P(All, TtsVoices,
                         ::testing::Values(TtsVoice::Kal16, TtsVoice::Slt, TtsVoice::Rms, TtsVoice::Awb),
                         [](const auto& i) { return std::string(ttsVoiceName(i.param)); });

TEST(Tts, DiphthongsSplitSyllablesStressAndTones) {
  TtsResult r = synthesize("The boy enjoyed a good job.");
  std::vector<std::string> ph = labels(*r.timeline.phones());
  // "boy" = b ao y (§2.4.2)
  auto b = std::find(ph.begin(), ph.end(), "b");
  ASSERT_NE(b, ph.end());
  EXPECT_EQ(*(b + 1), "ao");
  EXPECT_EQ(*(b + 2), "y");
  const Tier* syl = r.timeline.syllables();
  ASSERT_NE(syl, nullptr);
  EXPECT_EQ(syl->intervals.size(), 7u);  // en-joyed has two
  const Tier* stress = r.timeline.findTier("stress");
  ASSERT_NE(stress, nullptr);
  ASSERT_EQ(stress->intervals.size(), syl->intervals.size());
  EXPECT_EQ(stress->intervals[2].text, "0");  // EN-
  EXPECT_EQ(stress->intervals[3].text, "1");  // -JOYED
  const Tier* tones = r.timeline.findTier("tones");
  ASSERT_NE(tones, nullptr);
  bool accent = false;
  for (const auto& p : tones->points) accent = accent || p.text.find('*') != std::string::npos;
  EXPECT_TRUE(accent);
  EXPECT_EQ(tones->points.back().text, "L-L%");
  const Tier* breaks = r.timeline.findTier("breaks");
  ASSERT_NE(breaks, nullptr);
  EXPECT_EQ(breaks->points.back().text, "4");
}

TEST(Tts, NumbersAndUnknownWords) {
  TtsResult r = synthesize("I saw 23 blorptastic zebras.");
  std::vector<std::string> w = labels(*r.timeline.words());
  EXPECT_EQ(w, (std::vector<std::string>{"i", "saw", "twenty", "three", "blorptastic", "zebras"}));
  const auto& odd = r.timeline.words()->intervals[4];
  int phones = 0;
  for (const auto& p : r.timeline.phones()->intervals)
    if (p.range.begin >= odd.range.begin && p.range.end <= odd.range.end) ++phones;
  EXPECT_GE(phones, 8);  // letter-to-sound gave it a pronunciation
}

TEST(Tts, PausesAreInsertedAsSilenceAndMarkersAreTimed) {
  TtsResult plain = synthesize("Good morning. How are you?");
  TtsResult marked = synthesize("Good morning. \\!si=300 Expr(mouth, *smile_1*, 1300, 60) How are you?");
  EXPECT_NEAR(marked.audio.duration().count() - plain.audio.duration().count(), 0.3, kOneSample);
  ASSERT_EQ(marked.markers.size(), 2u);
  const auto& how = marked.timeline.words()->intervals[2];
  EXPECT_EQ(how.text, "how");
  // The expression starts with the word after it; the pause ends there too.
  EXPECT_NEAR(marked.markers[1].time.count(), how.range.begin.count(), kOneSample);
  auto* e = std::get_if<ExpressionMarker>(&marked.markers[1].marker.what);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->part, "mouth");
  EXPECT_EQ(e->name, "smile_1");
  EXPECT_DOUBLE_EQ(e->duration.count(), 1.3);
  EXPECT_EQ(e->intensityPercent, 60);
  Seconds pauseAt = marked.markers[0].time;
  EXPECT_LT(rms(marked.audio, pauseAt + Seconds(0.01), pauseAt + Seconds(0.29)), 1e-4);
  // The phone tier has one silence across the pause, and the words after it moved by 300 ms.
  const LabelInterval* sil = marked.timeline.phones()->intervalAt(pauseAt + Seconds(0.15));
  ASSERT_NE(sil, nullptr);
  EXPECT_EQ(sil->text, "sil");
  EXPECT_NEAR(how.range.begin.count() - plain.timeline.words()->intervals[2].range.begin.count(), 0.3, 2 * kOneSample);
  const Tier* events = marked.timeline.findTier("events");
  ASSERT_NE(events, nullptr);
  ASSERT_EQ(events->points.size(), 2u);
  EXPECT_EQ(events->points[1].text, "Expr(mouth, *smile_1*, 1300, 60)");
  EXPECT_FALSE(marked.timeline.problem());
}

TEST(Tts, PausesAtTheEdges) {
  TtsResult plain = synthesize("Hello.");
  TtsResult r = synthesize("\\!si=200 Hello. \\!si=400");
  EXPECT_NEAR(r.audio.duration().count() - plain.audio.duration().count(), 0.6, 2 * kOneSample);
  EXPECT_EQ(r.timeline.phones()->intervals.front().text, "sil");
  EXPECT_EQ(r.timeline.phones()->intervals.back().text, "sil");
  EXPECT_FALSE(r.timeline.problem());
  EXPECT_NO_THROW(synthesize("\\!si=500"));  // a pause alone is something to render
}

TEST(Tts, MalformedMarkupQuotesTheMarker) {
  const char* bad[] = {"Hello \\!si=abc there",
                       "Hello \\!xx=3 there",
                       "Hi Expr(mouth, smile, 100) there",
                       "Hi Expr(mouth, smile, 100, 150) there",
                       "Hi Expr(mouth, smile, 100, 50",
                       "Hi \\!si=0 there"};
  for (const char* text : bad) {
    try {
      synthesize(text);
      ADD_FAILURE() << text;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("malformed marker \""), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(synthesize(""), DataError);
  EXPECT_THROW(synthesize("  ... !! "), DataError);
  EXPECT_EQ(parseMarkup("MyExpr(a,b,1,2) stays").markers.size(), 0u);
}
