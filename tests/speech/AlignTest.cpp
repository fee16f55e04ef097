#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/speech/Aligner.h"
#include "thead/speech/AlignmentEvaluation.h"
#include "thead/speech/Tts.h"

using namespace thead::core;

namespace {
Tier tier(std::initializer_list<std::tuple<double, double, const char*>> items) {
  Tier t = Tier::intervalTier("phones");
  for (auto [b, e, l] : items) t.intervals.push_back({{Seconds(b), Seconds(e)}, l});
  return t;
}
bool haveModel() { return std::filesystem::exists(AlignOptions{}.acousticModel / "mdef"); }
/// The issue's goal on TTS audio (these four sentences: 95.5%; 160 demo sentences of the four
/// voices: 93.6%; the learned boundary model never heard any of them).
constexpr double kMinTtsWithin20ms = 0.92;
}  // namespace

TEST(AlignmentEvaluation, HandMadeCases) {
  // Reference: sil 0-0.1, b 0.1-0.2, aa 0.2-0.4, t 0.4-0.5, sil 0.5-0.6.
  Tier ref = tier({{0, 0.1, "sil"}, {0.1, 0.2, "b"}, {0.2, 0.4, "aa"}, {0.4, 0.5, "t"}, {0.5, 0.6, "sil"}});
  // Hypothesis: boundaries off by +5, -15, +30 and 0 ms.
  Tier hyp = tier({{0, 0.105, "sil"}, {0.105, 0.185, "b"}, {0.185, 0.43, "aa"}, {0.43, 0.5, "t"}, {0.5, 0.6, "sil"}});
  AlignmentEvaluation ev = evaluateAlignment(ref, PhoneSet::Thesis, hyp, PhoneSet::Thesis);
  ASSERT_EQ(ev.all.count(), 4u);
  EXPECT_DOUBLE_EQ(ev.all.within(0.010), 0.5);   // +5 and 0
  EXPECT_DOUBLE_EQ(ev.all.within(0.020), 0.75);  // and -15
  EXPECT_NEAR(ev.all.meanAbsError(), 0.0125, 1e-12);
  EXPECT_NEAR(ev.all.meanError(), 0.005, 1e-12);
  EXPECT_EQ(ev.byClass.at("stop").count(), 2u);
  EXPECT_EQ(ev.closures.reference, 1);
  EXPECT_EQ(ev.closures.found, 1);
  EXPECT_NEAR(ev.closures.onsetErrors.at(0), 0.005, 1e-12);
  EXPECT_NE(ev.report().find("75.0%"), std::string::npos) << ev.report();
}

TEST(AlignmentEvaluation, TimitClosuresFoldAndInsertionsAreSkipped) {
  // TIMIT: h# pcl p aa m h#  (the p starts at its closure)
  Tier ref = tier(
      {{0, 0.1, "h#"}, {0.1, 0.15, "pcl"}, {0.15, 0.17, "p"}, {0.17, 0.3, "aa"}, {0.3, 0.4, "m"}, {0.4, 0.5, "h#"}});
  // Hypothesis in CMU phones with an inserted schwa: SIL P AA AH M SIL
  Tier hyp = tier({{0, 0.11, "SIL"},
                   {0.11, 0.18, "P"},
                   {0.18, 0.28, "AA"},
                   {0.28, 0.31, "AH0"},
                   {0.31, 0.42, "M"},
                   {0.42, 0.5, "SIL"}});
  AlignmentEvaluation ev = evaluateAlignment(ref, PhoneSet::Timit, hyp, PhoneSet::Cmu);
  EXPECT_EQ(ev.referencePhones, 5);
  EXPECT_EQ(ev.hypothesisPhones, 6);
  EXPECT_EQ(ev.matchedPhones, 5);
  ASSERT_EQ(ev.all.count(), 4u);  // p, aa, m, sil after them
  EXPECT_NEAR(ev.all.errors[0], 0.01, 1e-12);
  EXPECT_NEAR(ev.all.errors[1], 0.01, 1e-12);
  EXPECT_NEAR(ev.all.errors[2], 0.01, 1e-12);
  EXPECT_NEAR(ev.all.errors[3], 0.02, 1e-12);
  EXPECT_EQ(ev.closures.reference, 2);  // pcl p, m
  EXPECT_EQ(ev.closures.found, 2);
  AlignmentEvaluation pooled;
  pooled.add(ev);
  pooled.add(ev);
  EXPECT_EQ(pooled.all.count(), 8u);
  EXPECT_EQ(pooled.closures.reference, 4);
}

TEST(AlignmentEvaluation, MissedClosure) {
  Tier ref = tier({{0, 0.1, "sil"}, {0.1, 0.2, "m"}, {0.2, 0.3, "aa"}});
  Tier hyp = tier({{0, 0.1, "sil"}, {0.1, 0.2, "n"}, {0.2, 0.3, "aa"}});
  AlignmentEvaluation ev = evaluateAlignment(ref, PhoneSet::Thesis, hyp, PhoneSet::Thesis);
  EXPECT_EQ(ev.closures.found, 0);
  EXPECT_DOUBLE_EQ(ev.closures.foundRate(), 0.0);
}

TEST(Aligner, AlignsTtsAudioToItsKnownTimeline) {
  if (!haveModel()) GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  AlignOptions ao;
  ao.speech = SpeechKind::Synthetic;  // the boundary model learned from the TTS voices
  Aligner aligner(ao);
  AlignmentEvaluation total;
  const char* sentences[] = {
      "The quick brown fox jumps over the lazy dog.", "Peter picked a peck of pickled peppers from the garden.",
      "Measure the pleasure of leisure in a beige garage.", "Many merry men marched up the hill to meet the mayor."};
  for (const char* s : sentences) {
    TtsOptions o;
    o.voice = TtsVoice::Slt;
    TtsResult tts = synthesize(s, o);
    AlignResult r = aligner.align(tts.audio, s);
    ASSERT_NE(r.timeline.words(), nullptr);
    EXPECT_EQ(r.timeline.words()->intervals.size(), tts.timeline.words()->intervals.size()) << s;
    EXPECT_NEAR(r.timeline.extent.end.count(), tts.audio.duration().count(), 1e-9);
    EXPECT_FALSE(r.timeline.problem());
    EXPECT_NE(r.timeline.syllables(), nullptr);
    total.add(evaluateAlignment(*tts.timeline.phones(), PhoneSet::Thesis, *r.timeline.phones(), PhoneSet::Thesis));
  }
  EXPECT_GE(total.all.within(0.020), kMinTtsWithin20ms) << total.report();
  EXPECT_GE(total.closures.foundRate(), 0.95) << total.report();
}

TEST(Aligner, LetterToSoundForUnknownWords) {
  if (!haveModel()) GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  TtsResult tts = synthesize("The blorptastic zebra sang.");
  Aligner aligner;
  AlignResult r = aligner.align(tts.audio, "The blorptastic zebra sang.");
  EXPECT_EQ(r.lettersToSound, std::vector<std::string>{"blorptastic"});
  EXPECT_EQ(r.timeline.words()->intervals.at(1).text, "blorptastic");
}

TEST(Aligner, BadInputIsAClearError) {
  if (!haveModel()) GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  Aligner aligner;
  TtsResult tts = synthesize("Hello there.");
  AudioBuffer empty;
  EXPECT_THROW(aligner.align(empty, "hello"), DataError);
  AudioBuffer silent;
  silent.samples.assign(16000, 0.0f);
  EXPECT_THROW(aligner.align(silent, "hello"), DataError);
  EXPECT_THROW(aligner.align(tts.audio, " ... "), DataError);
  try {
    aligner.align(tts.audio,
                  "this transcript is far too long for less than one second of speech, it goes on and on "
                  "and on with many more words than anyone could say so quickly");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("too short"), std::string::npos) << e.what();
  }
  // The aligner is still usable after errors.
  EXPECT_NO_THROW(aligner.align(tts.audio, "Hello there."));
}

#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"

namespace {
/// What the aligner achieves on the 28 hand-labelled TIMIT sentences: 88.4%, but the built-in
/// recorded-speech boundary model was trained on them, so this guards against regressions
/// only. Each speaker left out of its training in turn (BoundaryCrossValidation below): 79.6%
/// (the decoder alone: 74.0%); the goal is 0.88 (see the issue's note). Closures: 100% found,
/// 90.7% of onsets within 20 ms.
constexpr double kMinTimitWithin20ms = 0.86;
constexpr double kMinClosuresFound = 0.95;
constexpr double kMinClosureOnsetsWithin20ms = 0.60;
}  // namespace

TEST(Aligner, HandLabelledTimitSample) {
  if (!haveModel()) GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  THEAD_REQUIRE_SHARED_DATA(dir, "timit-sample");
  Aligner aligner;
  AlignmentEvaluation total;
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.path().extension() != ".wav") continue;
    auto base = e.path();
    base.replace_extension();
    std::string txt = readTextFile(base.string() + ".txt").utf8;
    auto f = splitWhitespace(txt);
    std::string transcript = txt.substr(txt.find(f.at(2)));  // "start end sentence"
    AlignResult r = aligner.align(decodeAudio(e.path()), transcript);
    LabelTimeline ref = readLabels(base.string() + ".phn", {LabelFormat::TimitPhn});
    total.add(evaluateAlignment(*ref.phones(), PhoneSet::Timit, *r.timeline.phones(), PhoneSet::Thesis));
    ++files;
  }
  EXPECT_EQ(files, 28);
  EXPECT_GE(total.all.within(0.020), kMinTimitWithin20ms) << total.report();
  EXPECT_GE(total.closures.foundRate(), kMinClosuresFound) << total.report();
  EXPECT_GE(total.closures.onsetWithin(0.020), kMinClosureOnsetsWithin20ms) << total.report();
}

#include "thead/speech/BoundaryCorpus.h"

namespace {
/// Each TIMIT speaker left out of the boundary model's training in turn, refined by what the
/// other three taught it: 74.0% -> 79.6% within 20 ms with the shipped settings (40 epochs);
/// with the 15 epochs here 74.0% -> 79.4%.
constexpr double kMinCrossValidatedGain = 0.03;
}  // namespace

TEST(BoundaryCrossValidation, ASpeakerLeftOutGainsFromTheOthers) {
  if (!haveModel()) GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  THEAD_REQUIRE_SHARED_DATA(dir, "timit-sample");
  BoundaryCorpusOptions co;
  co.voices.clear();  // hand-labelled speech only, as the built-in recorded-speech model
  co.referenceFolders = {dir};
  NullProgress np;
  BoundaryCorpus corpus = collectBoundaryCorpus(co, np);
  EXPECT_EQ(corpus.referenceSentences, 28);
  EXPECT_EQ(corpus.warpedSentences, 28 * 4);
  // Each recording's warped copies come before it: audio and labels 1/f as long.
  ASSERT_GE(corpus.sentences.size(), 5u);
  const BoundaryTrainingSentence& original = corpus.sentences[4];
  ASSERT_FALSE(corpus.warped[4]);
  for (size_t k = 0; k < 4; ++k) {
    ASSERT_TRUE(corpus.warped[k]);
    const double f = co.referenceWarps[k];
    const BoundaryTrainingSentence& w = corpus.sentences[k];
    EXPECT_NEAR(w.audio.duration().count(), original.audio.duration().count() / f, 1e-3);
    ASSERT_EQ(w.reference.intervals.size(), original.reference.intervals.size());
    EXPECT_NEAR(w.reference.intervals[3].range.begin.count(), original.reference.intervals[3].range.begin.count() / f,
                1e-9);
    EXPECT_LE(w.reference.intervals.back().range.end, w.audio.duration());
  }
  BoundaryTrainOptions to;
  to.epochs = 15;
  BoundaryCrossValidation cv = crossValidateBoundaryModel(corpus, to, np);
  ASSERT_EQ(cv.folds.size(), 4u);  // the four speakers' folders
  int sentences = 0;
  for (const auto& f : cv.folds) sentences += f.sentences;
  EXPECT_EQ(sentences, 28);  // the originals scored, never a warped copy
  std::printf("TIMIT, each speaker left out: %.1f%% -> %.1f%% of %zu boundaries within 20 ms\n",
              100 * cv.decoder.all.within(0.020), 100 * cv.refined.all.within(0.020), cv.refined.all.count());
  EXPECT_GE(cv.refined.all.within(0.020), cv.decoder.all.within(0.020) + kMinCrossValidatedGain)
      << "decoder:\n"
      << cv.decoder.report() << "refined:\n"
      << cv.refined.report();
  // A single folder cannot be cross-validated.
  BoundaryCorpus one = corpus;
  for (auto& g : one.groups)
    if (!g.empty()) g = "one";
  EXPECT_THROW(crossValidateBoundaryModel(one, to, np), DataError);
}

#include "thead/speech/LabelSession.h"

TEST(LabelSession, TheSessionsSpeechPicksTheBoundaryModel) {
  if (!haveModel()) GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  thead::test::TempDir dir;
  const std::string text = "Bob bought a big blue bag.";
  TtsResult tts = synthesize(text);
  Session s = Session::create(dir / "s", "tts");
  std::filesystem::create_directories(dir / "s/audio");
  writeWav(dir / "s/audio/a.wav", tts.audio);
  Sentence st;
  st.id = "a";
  st.audio = "audio/a.wav";
  st.transcript = text;
  s.add(st);
  s.setSyntheticSpeech(true);
  s.save();
  auto phones = [&](SpeechKind kind) {
    AlignOptions ao;
    ao.speech = kind;
    return *Aligner(ao).align(tts.audio, text).timeline.phones();
  };
  auto labelled = [&](const LabelSessionOptions& o) {
    NullProgress np;
    LabelSessionReport r = labelSession(s, o, np);
    EXPECT_EQ(r.batch.done, 1);
    return *readLabels(s.resolve(s.find("a")->labels)).phones();
  };
  auto begins = [](const Tier& t) {
    std::vector<double> b;
    for (const auto& iv : t.intervals) b.push_back(iv.range.begin.count());
    return b;
  };
  const std::vector<double> synthetic = begins(phones(SpeechKind::Synthetic)),
                            recorded = begins(phones(SpeechKind::Recorded));
  ASSERT_NE(synthetic, recorded);  // the two models place some boundaries apart
  auto near = [](const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (std::abs(a[i] - b[i]) > 1e-3) return false;  // the phoneme file's millisecond precision
    return true;
  };
  LabelSessionOptions o;
  EXPECT_TRUE(near(begins(labelled(o)), synthetic));  // what the session says
  o.redo = true;
  o.speech = SpeechKind::Recorded;
  EXPECT_TRUE(near(begins(labelled(o)), recorded));  // told otherwise
}

namespace {
/// Two minutes of GRID s1 in one recording against GRID's own word alignments: at least this
/// share of the word boundaries within 100 ms. Measured 94.6% on ten minutes (200 sentences;
/// median error 20 ms, docs/speech.md); before AlignOptions::longSeconds, ten minutes found no
/// alignment at all.
constexpr double kLongWithin100ms = 0.90;
}  // namespace

TEST(Aligner, MinutesOfSpeechInOneRecordingAreAligned) {
  if (!haveModel()) GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  THEAD_REQUIRE_SHARED_DATA(dir, "grid/s1");
  std::vector<std::filesystem::path> clips;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".mpg") clips.push_back(e.path());
  std::sort(clips.begin(), clips.end());
  clips.resize(40);  // 119 s
  AudioBuffer all;
  std::string transcript;
  std::vector<LabelInterval> truth;
  for (const auto& c : clips) {
    const double offset = all.duration().count();
    const AudioBuffer a = decodeAudio(c);
    all.samples.insert(all.samples.end(), a.samples.begin(), a.samples.end());
    auto align = c;
    const LabelTimeline t = readLabels(align.replace_extension(".align"));
    for (const auto& w : t.words()->intervals) {
      if (w.text == "sil" || w.text == "sp") continue;
      transcript += w.text + " ";
      truth.push_back({{w.range.begin + Seconds(offset), w.range.end + Seconds(offset)}, w.text});
    }
  }
  ASSERT_GT(all.duration().count(), AlignOptions{}.longSeconds);
  Aligner aligner;
  const AlignResult r = aligner.align(all, transcript);
  const auto& words = r.timeline.words()->intervals;
  ASSERT_EQ(words.size(), truth.size());
  std::vector<double> errors;
  for (size_t i = 0; i < words.size(); ++i) {
    ASSERT_EQ(words[i].text, truth[i].text) << i;
    errors.push_back(std::abs((words[i].range.begin - truth[i].range.begin).count()));
    errors.push_back(std::abs((words[i].range.end - truth[i].range.end).count()));
  }
  std::sort(errors.begin(), errors.end());
  const double within = static_cast<double>(std::upper_bound(errors.begin(), errors.end(), 0.1) - errors.begin()) /
                        static_cast<double>(errors.size());
  std::printf("%.0f s of GRID s1, %zu words: boundaries' median error %.0f ms, %.1f%% within 100 ms\n",
              all.duration().count(), words.size(), 1000 * errors[errors.size() / 2], 100 * within);
  EXPECT_GE(within, kLongWithin100ms);
}
