// Unit selection (thesis §3.3): on small databases whose best path is known by hand, the pieces
// of the cost (Eq. 3-1..3-7), and on a virtual-talent model.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/database/BuildModel.h"
#include "thead/database/ModelDatabase.h"
#include "thead/labels/LabelFormat.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/synthesis/AnimationScript.h"
#include "thead/synthesis/Evaluation.h"
#include "thead/synthesis/UnitSelection.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

/// A database of sequences given as phoneme lists; each entry's one feature is its phoneme's
/// "openness" so that the visual distance follows the phonemes.
SelectionDatabase makeDb(const std::vector<std::vector<Phoneme>>& seqs) {
  SelectionDatabase db;
  db.featureCount = 1;
  int64_t id = 0;
  for (size_t s = 0; s < seqs.size(); ++s)
    for (size_t f = 0; f < seqs[s].size(); ++f) {
      db.frameId.push_back(id++);
      db.sequence.push_back(static_cast<int32_t>(s));
      db.frame.push_back(static_cast<int32_t>(f));
      db.phoneme.push_back(static_cast<uint8_t>(index(seqs[s][f])));
      db.features.push_back(isVowel(seqs[s][f]) ? 1.f : 0.f);
      db.opening.push_back(isVowel(seqs[s][f]) ? 6.f : (seqs[s][f] == Phoneme::Sil ? 1.5f : 0.f));
    }
  for (size_t s = 0; s < seqs.size(); ++s) db.sequenceNames.push_back("s" + std::to_string(s));
  for (int a = 0; a < kPhonemeCount; ++a)
    for (int b = 0; b < kPhonemeCount; ++b) db.distances.d[a][b] = a == b ? 0.f : 1.f;
  db.buildLookup(0);
  return db;
}

// A floor, not the goal (asserted on 100 sentences below): with two sentences to choose from,
// one sentence's correlation swings (measured 0.30; 0.52 with the thesis's dearer skips, which
// over the 100 sentences do worse: 0.911 against 0.929).
constexpr double kLooFloor = 0.2;
// The goals with a 100-sentence talent (measured 0.907 with 4.5-frame segments with its sound,
// 0.907 and 6.9 frames from the labels alone; 0.918 and 0.914 before the continuations).
constexpr double kTalentLooCorrelation = 0.9;
constexpr double kTalentSegmentFrames = 4.0;

const Phoneme S = Phoneme::Sil, M = Phoneme::M, AA = Phoneme::Aa, P = Phoneme::P, IY = Phoneme::Iy;

}  // namespace

TEST(UnitSelection, TakesTheWholeRecordingThatMatchesTheTarget) {
  SelectionDatabase db = makeDb({{S, S, P, IY, IY, P, S, S}, {S, S, M, AA, AA, M, S, S}});
  SelectionOptions o;
  SelectionResult r = selectUnits(db, {S, S, M, AA, AA, M, S, S}, o);
  ASSERT_EQ(r.path.size(), 8u);
  for (size_t t = 0; t < 8; ++t) {
    EXPECT_EQ(r.path[t].sequence, 1) << t;
    EXPECT_EQ(r.path[t].frame, static_cast<int>(t)) << t;
    EXPECT_FLOAT_EQ(r.path[t].targetCost, 0.f) << t;
  }
  EXPECT_EQ(r.segments(), 1);
  EXPECT_DOUBLE_EQ(r.averageSegmentLength(), 8.0);
  // The other sentence for the other target.
  SelectionResult r2 = selectUnits(db, {S, S, P, IY, IY, P, S, S}, o);
  for (const auto& f : r2.path) EXPECT_EQ(f.sequence, 0);
}

TEST(UnitSelection, JoinsTwoRecordingsWhereTheTargetNeedsBoth) {
  // Target "m aa" then "p iy": the first half from sequence 1, the second from sequence 0, one
  // junction.
  SelectionDatabase db = makeDb({{S, P, IY, IY, S}, {S, M, AA, AA, S}});
  SelectionOptions o;
  o.nl = o.nr = 1;
  SelectionResult r = selectUnits(db, {S, M, AA, AA, P, IY, IY, S}, o);
  EXPECT_EQ(r.path[1].sequence, 1);
  EXPECT_EQ(r.path[2].sequence, 1);
  EXPECT_EQ(r.path[5].sequence, 0);
  EXPECT_EQ(r.path[6].sequence, 0);
  for (size_t t = 0; t < r.path.size(); ++t)
    EXPECT_EQ(static_cast<int>(r.path[t].target),
              static_cast<int>(std::vector<Phoneme>{S, M, AA, AA, P, IY, IY, S}[t]));
  EXPECT_LE(r.segments(), 3);
}

TEST(UnitSelection, CostsFollowTheThesis) {
  SelectionOptions o;
  EXPECT_EQ(o.skipCost(1, true), 0);
  EXPECT_GT(o.skipCost(0, true), 0);  // a repeated frame: w1
  EXPECT_DOUBLE_EQ(o.skipCost(0, true), o.skipBase);
  EXPECT_LT(o.skipCost(0, true), o.skipCost(2, true));  // w1 < w2
  EXPECT_LT(o.skipCost(2, true), o.skipCost(4, true));
  EXPECT_DOUBLE_EQ(o.skipCost(5, true), o.skipCost(50, true));                  // w_p from p on
  EXPECT_DOUBLE_EQ(o.skipCost(1, false), o.skipCost(50, true));                 // another sequence: w_p
  EXPECT_NEAR(o.skipCost(3, true) / o.skipCost(2, true), o.skipGrowth, 1e-12);  // exponential
  // Target cost (Eq. 3-2): a candidate whose context differs only at one side costs the
  // weight share of the differing frames.
  SelectionDatabase db = makeDb({{S, S, S, M, AA}, {S, S, S, M, IY}});
  o.nl = 0, o.nr = 1, o.alpha = 0;
  SelectionResult r = selectUnits(db, {M, AA}, o);
  // Frame 0 targets m with "aa" next: sequence 0 costs 0, sequence 1 costs half (one of two
  // equally weighted frames differs).
  EXPECT_EQ(r.path[0].sequence, 0);
  EXPECT_FLOAT_EQ(r.path[0].targetCost, 0.f);
}

TEST(UnitSelection, TheBeamFollowsEquation3_3) {
  // Forty identical recordings of one phoneme: every candidate costs 0, so the beam is minlen.
  std::vector<std::vector<Phoneme>> seqs(40, std::vector<Phoneme>{S, AA, S});
  SelectionDatabase db = makeDb(seqs);
  SelectionOptions o;
  o.minLen = 5;
  o.maxLen = 30;
  SelectionResult r = selectUnits(db, {S, AA, S}, o);
  EXPECT_EQ(r.graphNodes, 3 * 5);
  // Their equal contexts form one group, its cost computed once; ties go to the first recorded.
  const auto& aa = db.lists[db.listOf[index(AA)]];
  EXPECT_EQ(aa.entries.size(), 40u);
  EXPECT_EQ(aa.groups(), 1u);
  EXPECT_EQ(r.path[1].sequence, 0);
  // A target nobody said well (every candidate costs more than maxcost): maxlen.
  for (int a = 0; a < kPhonemeCount; ++a)
    for (int b = 0; b < kPhonemeCount; ++b) db.distances.d[a][b] = a == b ? 0.5f : 1.f;
  SelectionResult r2 = selectUnits(db, {S, AA, S}, o);
  EXPECT_EQ(r2.graphNodes, 3 * 30);
}

TEST(UnitSelection, BadInputIsAClearError) {
  SelectionDatabase db = makeDb({{S, AA, S}});
  SelectionOptions o;
  o.minLen = 10, o.maxLen = 5;
  EXPECT_THROW(selectUnits(db, {S}, o), DataError);
  EXPECT_THROW(selectUnits(SelectionDatabase{}, {S}, SelectionOptions{}), DataError);
  EXPECT_TRUE(selectUnits(db, {}, SelectionOptions{}).path.empty());
  LabelTimeline noPhones;
  EXPECT_THROW(targetPhonemes(noPhones, 30), DataError);
}

TEST(UnitSelection, OnTheVirtualTalentASentenceComesBackFromItsOwnRecording) {
  test::TempDir dir;
  HeadModel head = buildGenericHead();
  TalentRecordOptions ro;
  ro.seed = 6;
  NullProgress np;
  const std::vector<std::string> sentences{"Peter picked a peck of pickled peppers.", "Bob bought a big blue map.",
                                           "Father saw a large car at the farm."};
  ASSERT_EQ(createTalentModel({dir / "s", dir / "m", head}, TalentModelOptions::virtualTalentTruth(sentences, ro), np)
                .recording->batch.done,
            3);
  ModelDatabase model = ModelDatabase::open(dir / "m");
  SelectionDatabase db = SelectionDatabase::fromModel(model);
  ASSERT_GT(db.size(), 100u);
  EXPECT_DOUBLE_EQ(db.fps, 30.0);  // the talent's rate, from the frames' times
  // The second sentence from its own labels: its own frames are a perfect match.
  std::vector<Phoneme> target = targetPhonemes(readLabels(dir / "s/truth/t002.phn"), 30);
  SelectionResult r = selectUnits(db, target, SelectionOptions{});
  ASSERT_EQ(r.path.size(), target.size());
  int own = 0;
  for (const auto& f : r.path) own += f.sequence == 1;
  EXPECT_GT(own, static_cast<int>(0.8 * r.path.size())) << "frames from the sentence itself";
  EXPECT_LT(r.averageTargetCost(), 0.05);
  EXPECT_GE(r.averageSegmentLength(), 8.0);
  // Left out, it is rebuilt from the two others: the mouth still follows the speech.
  LeaveOneOutResult loo = leaveOneOut(db, "t002", SelectionOptions{});
  std::printf(
      "virtual talent, 3 sentences, t002 left out: correlation %.3f, RMS %.2f mm, closures %d of %d, segment %.1f\n",
      loo.correlation, loo.rmsMm, loo.closuresHit, loo.closures, loo.averageSegmentLength);
  EXPECT_GT(loo.correlation, kLooFloor);
  EXPECT_GT(loo.closures, 3);
  EXPECT_EQ(loo.closuresHit, loo.closures) << "the closure constraint finds a closed m, b or p for each";
}

TEST(LeaveOneOut, ComparesTheChosenMouthWithTheRecordedOne) {
  // Two recordings of the same words: each, left out, is rebuilt from the other.
  SelectionDatabase db = makeDb({{S, S, M, AA, AA, M, AA, S, S}, {S, S, M, AA, AA, M, AA, S, S}, {S, P, IY, IY, P, S}});
  LeaveOneOutResult r = leaveOneOut(db, "s0", SelectionOptions{});
  ASSERT_EQ(r.target.size(), 9u);
  EXPECT_NEAR(r.correlation, 1.0, 1e-9);
  EXPECT_NEAR(r.rmsMm, 0.0, 1e-9);
  EXPECT_EQ(r.closures, 2);
  EXPECT_EQ(r.closuresHit, 2);
  EXPECT_DOUBLE_EQ(r.averageSegmentLength, 9.0);
  // Without a second recording of "m aa", the closures come from "p iy" (closed too) but the
  // vowels are wrong.
  LeaveOneOutResult alone = leaveOneOut(db.without(1), "s0", SelectionOptions{});
  EXPECT_EQ(alone.closuresHit, 2);
  EXPECT_THROW(leaveOneOut(db, "nope", SelectionOptions{}), DataError);
  // A sentence whose mouth the analysis lost has no correlation, and the mean leaves it out.
  SelectionDatabase lost = db;
  for (size_t e = 0; e < lost.size(); ++e)
    if (lost.sequence[e] == 1) lost.opening[e] = NAN;
  LeaveOneOutResult none = leaveOneOut(lost, "s1", SelectionOptions{});
  EXPECT_TRUE(std::isnan(none.correlation));
  EXPECT_TRUE(std::isnan(none.rmsMm));
  const EvaluationReport sum = summarize({r, none});
  EXPECT_EQ(sum.sentences, 2);
  EXPECT_EQ(sum.correlated, 1);
  EXPECT_NEAR(sum.correlation, 1.0, 1e-9);
}

TEST(LeaveOneOut, TheContextMeanReferenceFollowsTheOtherRecordingsOfTheSameContexts) {
  const std::vector<Phoneme> words{S, S, M, AA, AA, M, AA, S, S};
  SelectionDatabase db = makeDb({words, words, words, words});
  // Three recordings alike: the mean of their contexts is the fourth's own curve.
  EXPECT_NEAR(leaveOneOut(db, "s0", SelectionOptions{}).contextMeanCorrelation, 1.0, 1e-9);
  // A fourth said the other way round (6 mm less each: closed on the vowels, open on the m):
  // the others' mean goes against it.
  for (size_t e = 0; e < db.size(); ++e)
    if (db.sequence[e] == 3) db.opening[e] = 6.f - db.opening[e];
  EXPECT_NEAR(leaveOneOut(db, "s3", SelectionOptions{}).contextMeanCorrelation, -1.0, 1e-9);
  EXPECT_TRUE(std::isfinite(summarize({leaveOneOut(db, "s0", SelectionOptions{})}).contextMeanCorrelation));
}

TEST(UnitSelection, TheTrajectoryPrefersTheSamplesNearTheMeanOfTheirContext) {
  // Four recordings of the same "aa" in the same context: three open 6 mm, one 10 mm (the
  // first, which the thesis's search takes: all cost the same). The mean of the context is 7 mm.
  const std::vector<Phoneme> word{S, S, AA, AA, AA, S, S};
  SelectionDatabase db = makeDb({word, word, word, word});
  for (size_t e = 0; e < db.size(); ++e)
    if (db.sequence[e] == 0 && static_cast<Phoneme>(db.phoneme[e]) == AA) db.opening[e] = 10.f;
  db.buildLookup(0);
  std::array<uint32_t, 3> key{};
  {
    std::vector<std::array<uint32_t, 3>> keys;
    std::vector<uint8_t> ph;
    for (Phoneme p : word) ph.push_back(static_cast<uint8_t>(index(p)));
    contextKeys(ph.data(), ph.size(), keys);
    key = keys[3];  // the middle of the aa
  }
  EXPECT_NEAR(db.meanOpening(key), 7.0, 1e-6);
  SelectionOptions thesis;
  thesis.trajectoryWeight = 0;
  auto openings = [&](const SelectionOptions& o) {
    std::vector<float> v;
    for (const auto& f : selectUnits(db, word, o).path) v.push_back(db.opening[f.entry]);
    return v;
  };
  const auto plain = openings(thesis), followed = openings(SelectionOptions{});
  EXPECT_FLOAT_EQ(plain[3], 10.f);
  EXPECT_FLOAT_EQ(followed[3], 6.f);
  SelectionOptions bad;
  bad.trajectoryWeight = -1;
  EXPECT_FALSE(bad.isValid());
}

TEST(UnitSelection, TheAcousticTargetTakesTheSamplesThatSoundedLikeTheTarget) {
  // Two recordings of the same "aa": one loud and wide open (10 mm), one soft and half open
  // (4 mm). Their phonemes and contexts are the same; only their sound tells them apart.
  const std::vector<Phoneme> word{S, S, AA, AA, AA, S, S};
  SelectionDatabase db = makeDb({word, word});
  constexpr int D = SelectionDatabase::kAcousticDims;
  auto loudness = [&](size_t e) {
    return static_cast<Phoneme>(db.phoneme[e]) == AA ? (db.sequence[e] == 0 ? 1.f : -1.f) : 0.f;
  };
  db.acousticScale.fill(1.f);
  db.acoustics.assign(db.size() * D, 0.f);
  for (size_t e = 0; e < db.size(); ++e) {
    if (static_cast<Phoneme>(db.phoneme[e]) == AA) db.opening[e] = db.sequence[e] == 0 ? 10.f : 4.f;
    std::fill_n(db.acoustics.begin() + e * D, D, loudness(e));
  }
  db.buildLookup(0);
  auto soundOf = [&](float level) {
    std::vector<SelectionDatabase::AcousticFrame> frames(word.size());
    for (size_t t = 0; t < word.size(); ++t) frames[t].fill(word[t] == AA ? level : 0.f);
    return db.stackAcoustics(frames);
  };
  SelectionOptions o;
  o.acousticNeighbours = 1, o.acousticShare = 1;
  const std::vector<float> loud = acousticOpeningTarget(db, word, soundOf(1.f), o),
                           soft = acousticOpeningTarget(db, word, soundOf(-1.f), o);
  ASSERT_EQ(loud.size(), word.size());
  EXPECT_FLOAT_EQ(loud[3], 10.f);
  EXPECT_FLOAT_EQ(soft[3], 4.f);
  // Half and half with the context mean (7 mm).
  o.acousticShare = 0.5;
  EXPECT_FLOAT_EQ(acousticOpeningTarget(db, word, soundOf(1.f), o)[3], 8.5f);
  o.acousticShare = 1;
  // The search follows it: the loud target from the loud recording, the soft from the soft.
  auto chosen = [&](const std::vector<float>& heard) { return selectUnits(db, word, o, &heard).path[3].sequence; };
  EXPECT_EQ(chosen(loud), 0);
  EXPECT_EQ(chosen(soft), 1);
  // Leaving a recording out, the other is all there is; the evaluation says it used the sound.
  const LeaveOneOutResult r = leaveOneOut(db, "s0", o);
  EXPECT_TRUE(r.acousticTarget);
  EXPECT_FLOAT_EQ(static_cast<float>(r.synthesized[3]), 4.f);
  o.acousticNeighbours = 0;
  EXPECT_FALSE(leaveOneOut(db, "s0", o).acousticTarget);
  // The acoustics travel with the database's copies.
  EXPECT_EQ(db.without(1).acoustics.size(), db.acoustics.size() / 2);

  // Misuse and bad input.
  o.acousticNeighbours = 1;
  EXPECT_THROW(acousticOpeningTarget(db, word, std::vector<float>(D), o), DataError);  // one frame of sound for seven
  const std::vector<float> wrong(3, 1.f);
  EXPECT_THROW(selectUnits(db, word, o, &wrong), DataError);
  EXPECT_THROW(acousticOpeningTarget(makeDb({word}), word, soundOf(1.f), o), DataError);  // no acoustics stored
  SelectionOptions bad;
  bad.acousticShare = 1.5;
  EXPECT_FALSE(bad.isValid());
  bad = {};
  bad.acousticNeighbours = -1;
  EXPECT_FALSE(bad.isValid());
}

TEST(UnitSelection, ContinuationsKeepARecordedRunThatTheBeamCut) {
  // One recording of a long "aa" and a beam of one candidate: every frame's beam holds the same
  // first "aa" (all cost 0, ties to the first recorded), so the thesis's search repeats it.
  // The frames look a little different from one another (feature = frame number), so that a
  // step back costs its visual distance (Eq. 3-6 lets it skip for free).
  SelectionDatabase db = makeDb({{S, AA, AA, AA, AA, S}});
  for (size_t e = 0; e < db.size(); ++e) db.features[e] = static_cast<float>(db.frame[e]);
  const std::vector<Phoneme> target{AA, AA, AA, AA};
  SelectionOptions o;
  o.nl = o.nr = 0;
  o.minLen = o.maxLen = 1;
  o.trajectoryWeight = 0;
  o.continuations = 0;
  const SelectionResult thesis = selectUnits(db, target, o);
  EXPECT_EQ(thesis.segments(), 4);
  for (const auto& f : thesis.path) EXPECT_EQ(f.frame, 1);
  // The recorded successor of the best path so far joins each beam: one segment, frames 1-4.
  o.continuations = 1;
  const SelectionResult kept = selectUnits(db, target, o);
  EXPECT_EQ(kept.segments(), 1);
  for (size_t t = 0; t < target.size(); ++t) EXPECT_EQ(kept.path[t].frame, static_cast<int>(t) + 1);
  EXPECT_EQ(kept.graphNodes, thesis.graphNodes + 3);
  // A successor of another viseme class joins only where the search follows an opening target
  // (the sound of a recording, whose labels the aligner made): here the recording's "iy" where
  // the target still says "aa".
  const SelectionDatabase early = makeDb({{S, AA, AA, IY, IY, S}});
  const std::vector<Phoneme> late{AA, AA, AA, IY};
  o.trajectoryWeight = 1;
  const std::vector<float> heard(late.size(), 6.f);
  const int64_t labelled = selectUnits(early, late, o).graphNodes,
                followed = selectUnits(early, late, o, &heard).graphNodes;
  EXPECT_GT(followed, labelled);
  o.continuations = -1;
  EXPECT_FALSE(o.isValid());
  EXPECT_THROW(selectUnits(db, target, o), DataError);
}

TEST(UnitSelection, TheAcousticTargetOfASilenceLooksWhereInItsSilenceAFrameIs) {
  // Silences sound alike, but the talent opens his mouth in the three frames before he speaks
  // (3 mm) and not earlier: a silent frame's neighbours come from the same place in the
  // silences before the same phoneme.
  std::vector<Phoneme> sentence(10, S);
  for (Phoneme p : {M, AA, AA, AA, AA}) sentence.push_back(p);
  for (int i = 0; i < 6; ++i) sentence.push_back(S);
  SelectionDatabase db = makeDb(std::vector<std::vector<Phoneme>>(6, sentence));
  constexpr int D = SelectionDatabase::kAcousticDims;
  db.acousticScale.fill(1.f);
  db.acoustics.assign(db.size() * D, 0.f);
  for (size_t e = 0; e < db.size(); ++e)
    if (static_cast<Phoneme>(db.phoneme[e]) == S) db.opening[e] = db.frame[e] >= 7 && db.frame[e] < 10 ? 3.f : 0.f;
  db.buildLookup(0);
  const std::vector<float> sound = db.stackAcoustics(std::vector<SelectionDatabase::AcousticFrame>(sentence.size()));
  SelectionOptions o;
  o.acousticShare = 1;
  const std::vector<float> heard = acousticOpeningTarget(db, sentence, sound, o);
  for (int t = 1; t < 6; ++t) EXPECT_LT(heard[t], 0.5f) << t;    // early in the silence: closed
  for (int t = 7; t < 10; ++t) EXPECT_GT(heard[t], 2.f) << t;    // just before the "m": open (1-2-1 smoothed)
  for (int t = 16; t < 21; ++t) EXPECT_LT(heard[t], 0.5f) << t;  // after the speech: closed
}

TEST(UnitSelection, TheClosureConstraintPassesAClosedSample) {
  // The best match for "m aa" by context was recorded with the lips apart (a mislabelled or
  // badly measured closure); another recording closes. Without the constraint the search takes
  // the open one, with it the closed one.
  SelectionDatabase db = makeDb({{S, S, M, AA, AA, S, S}, {S, IY, M, AA, AA, S, S}});
  db.opening[2] = 3.0f;  // sequence 0's m: open
  const std::vector<Phoneme> target{S, S, M, AA, AA, S, S};
  SelectionOptions off;
  off.closurePenalty = 0;
  SelectionResult r0 = selectUnits(db, target, off);
  EXPECT_EQ(r0.path[2].sequence, 0);
  EXPECT_EQ(r0.closureWindows, 0);
  SelectionOptions on;
  SelectionResult r1 = selectUnits(db, target, on);
  EXPECT_EQ(r1.closureWindows, 1);
  EXPECT_TRUE(r1.missedClosures.empty());
  bool closed = false;
  for (int t = 1; t <= 3; ++t) closed = closed || db.opening[r1.path[t].entry] <= on.closedMm;
  EXPECT_TRUE(closed) << "a closed sample within the m and one frame either side";
  EXPECT_GT(r1.totalCost, r0.totalCost);  // it costs something: the other context
  // Nothing closed anywhere: the search says which closure it could not make.
  db.opening[2 + 7] = 3.0f;
  SelectionResult r2 = selectUnits(db, target, on);
  ASSERT_EQ(r2.missedClosures.size(), 1u);
  EXPECT_EQ(r2.missedClosures[0], 1);
}

TEST(UnitSelection, TwoBilabialsOneFrameApartEachNeedAClosedSample) {
  // "m aa p" (GRID's "by p" is b ay p): the m and the p are one frame apart, so their windows
  // (each run and a frame either side) touch. The recording that matches the target best closes
  // the m but not the p; another closes a p. One closed sample must not pass both.
  SelectionDatabase db = makeDb({{S, S, M, AA, P, IY, S, S}, {S, IY, IY, P, IY, IY, S, S}});
  db.opening[4] = 3.0f;  // sequence 0's p: open
  const std::vector<Phoneme> target{S, S, M, AA, P, IY, S, S};
  SelectionOptions o;
  SelectionResult r = selectUnits(db, target, o);
  EXPECT_EQ(r.closureWindows, 2);
  EXPECT_TRUE(r.missedClosures.empty());
  bool closedM = false, closedP = false;
  for (int t = 1; t <= 3; ++t) closedM = closedM || db.opening[r.path[t].entry] <= o.closedMm;
  for (int t = 4; t <= 5; ++t) closedP = closedP || db.opening[r.path[t].entry] <= o.closedMm;
  EXPECT_TRUE(closedM) << "the m closed";
  EXPECT_TRUE(closedP) << "the p closed by a sample of its own";
}

TEST(UnitSelection, TargetCostsAreThoseOfEquation3_2) {
  // A random database, checked against a direct evaluation of Eq. 3-2 for every chosen sample
  // (whichever vector kernel this processor runs).
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> ph(0, kPhonemeCount - 1), len(1, 6);
  std::vector<std::vector<Phoneme>> seqs(400);  // lists long enough for the 16-bit screen
  for (auto& q : seqs)
    while (q.size() < 50)
      for (int k = len(rng), p = ph(rng); k > 0; --k) q.push_back(static_cast<Phoneme>(p));
  SelectionDatabase db = makeDb(seqs);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (int a = 0; a < kPhonemeCount; ++a)
    for (int b = 0; b < kPhonemeCount; ++b) db.distances.d[a][b] = a == b ? 0.f : u(rng);
  db.buildLookup(3);
  std::vector<Phoneme> target;
  while (target.size() < 90)
    for (int k = len(rng), p = ph(rng); k > 0; --k) target.push_back(static_cast<Phoneme>(p));
  SelectionOptions o;
  SelectionResult r = selectUnits(db, target, o);
  std::printf("target-cost kernel: %s\n", unitSelectionKernel());
  const int n = static_cast<int>(target.size());
  for (int t = 0; t < n; ++t) {
    const int32_t e = r.path[t].entry;
    double sum = 0, wsum = 0;
    for (int i = -o.nl; i <= o.nr; ++i) {
      const double w = std::exp(-o.alpha * std::abs(i));
      const Phoneme tp = (t + i < 0 || t + i >= n) ? S : target[t + i];
      int32_t ue = e + i;  // the candidate's context, clamped to its sequence
      while (ue < 0 || db.sequence[ue] != db.sequence[e]) ue += ue < e ? 1 : -1;
      while (ue >= static_cast<int32_t>(db.size()) || db.sequence[ue] != db.sequence[e]) ue += ue < e ? 1 : -1;
      sum += w * db.distances.d[index(tp)][db.phoneme[ue]];
      wsum += w;
    }
    EXPECT_NEAR(r.path[t].targetCost, sum / wsum, 1e-5) << t;
  }
  // The same again, and the same after a search of another target (buffers are reused).
  SelectionResult again = selectUnits(db, target, o);
  std::vector<Phoneme> other(target.rbegin(), target.rend());
  selectUnits(db, other, o);
  SelectionResult third = selectUnits(db, target, o);
  EXPECT_EQ(again.graphNodes, r.graphNodes);
  EXPECT_EQ(third.graphNodes, r.graphNodes);
  for (int t = 0; t < n; ++t) {
    EXPECT_EQ(again.path[t].entry, r.path[t].entry) << t;
    EXPECT_EQ(third.path[t].entry, r.path[t].entry) << t;
  }
  // The plain loops choose the same beams and the same path.
  SelectionOptions plainLoops = o;
  plainLoops.kernels = SelectionKernels::Plain;
  const SelectionResult plain = selectUnits(db, target, plainLoops);
  EXPECT_EQ(plain.graphNodes, r.graphNodes);
  EXPECT_NEAR(plain.totalCost, r.totalCost, 1e-4 * r.totalCost);
  for (int t = 0; t < n; ++t) EXPECT_EQ(plain.path[t].entry, r.path[t].entry) << t;
  // The accumulated cost is the sum of Eq. 3-7 along the path.
  double acc = 0;
  for (const auto& f : r.path) acc += o.targetWeight * f.targetCost + o.concatWeight * f.concatCost;
  EXPECT_NEAR(r.totalCost, acc, 1e-3 * acc);
}

TEST(UnitSelection, SmallerDatabasesAndOtherContextsStillWork) {
  SelectionDatabase db = makeDb({{S, M, AA, S}, {S, P, IY, S}, {S, M, IY, S}});
  SelectionDatabase two = db.firstSequences(2, 0);  // sequences 1 and 2
  EXPECT_EQ(two.size(), 8u);
  EXPECT_EQ(two.sequence.front(), 1);
  SelectionOptions o;
  o.nl = o.nr = 3;  // lists laid out anew for these extents
  SelectionResult r = selectUnits(two, {S, M, IY, S}, o);
  for (const auto& f : r.path) EXPECT_EQ(f.sequence, 2);
}

TEST(AnimationScript, ResamplesTheRecordedRateToTheOutputRate) {
  // One 25-fps recording played whole; at 30 fps the script keeps the duration (30 frames for
  // 25) and blends neighbouring samples by time.
  SelectionDatabase db = makeDb({std::vector<Phoneme>(25, AA)});
  db.fps = 25;
  SelectionResult sel;
  for (int t = 0; t < 25; ++t) {
    SelectedFrame f;
    f.entry = t, f.sequence = 0, f.frame = t;
    sel.path.push_back(f);
  }
  TransitionOptions o;
  o.outputFps = 30;
  std::vector<ScriptFrame> s = makeAnimationScript(db, sel, o);
  ASSERT_EQ(s.size(), 30u);
  EXPECT_EQ(s[0].main, 0);
  EXPECT_EQ(s[0].blend, -1);
  // Output frame 1 is at 1/30 s = recorded frame 0.833: mostly frame 1, a sixth of frame 0.
  EXPECT_EQ(s[1].main, 1);
  EXPECT_EQ(s[1].blend, 0);
  EXPECT_NEAR(s[1].factor, 1.0 / 6, 1e-5);
  EXPECT_EQ(s[6].main, 5);  // 6/30 s = frame 5 exactly
  EXPECT_EQ(s[6].blend, -1);
  for (size_t t = 1; t < s.size(); ++t) EXPECT_GE(s[t].step, s[t - 1].step);
  o.outputFps = 25;
  EXPECT_EQ(makeAnimationScript(db, sel, o).size(), 25u);
}

TEST(Sweep, TheEvaluatorsFollowTheParameter) {
  SelectionDatabase db = makeDb({{S, S, M, AA, AA, M, AA, S, S},
                                 {S, S, M, AA, IY, M, AA, S, S},
                                 {S, P, IY, IY, P, S},
                                 {S, S, M, AA, AA, P, IY, S}});
  NullProgress np;
  std::vector<SweepPoint> pts =
      sweep(db, {"s0", "s1"}, SweepParameter::Skip, {0.001, 0.05, 2.0}, SelectionOptions{}, np);
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_EQ(pts[0].summary.sentences, 2);
  EXPECT_DOUBLE_EQ(pts[1].value, 0.05);
  // A wider beam: a larger graph (Fig. 3.14).
  std::vector<SweepPoint> beams = sweep(db, {"s0", "s1"}, SweepParameter::MaxLen, {5, 10, 40}, SelectionOptions{}, np);
  ASSERT_EQ(beams.size(), 3u);
  EXPECT_LE(beams[0].summary.graphNodesPerFrame, beams[1].summary.graphNodesPerFrame);
  EXPECT_LE(beams[1].summary.graphNodesPerFrame, beams[2].summary.graphNodesPerFrame);
  std::vector<SweepPoint> sizes = sweep(db, {"s0"}, SweepParameter::DatabaseSize, {1, 3}, SelectionOptions{}, np);
  ASSERT_EQ(sizes.size(), 2u);
  EXPECT_LE(sizes[1].summary.targetCost, sizes[0].summary.targetCost);  // more to choose from (Fig. 3.12)
  EXPECT_EQ(sweepParameterFromName("maxlen"), SweepParameter::MaxLen);
  EXPECT_THROW(sweepParameterFromName("speed"), DataError);
  EXPECT_THROW(sweep(db, {"s0"}, SweepParameter::MinLen, {0}, SelectionOptions{}, np), DataError);
  EXPECT_THROW(sweep(db, {"nope"}, SweepParameter::Skip, {0.1}, SelectionOptions{}, np), DataError);
  // Cancelled: stops between points.
  CancellableProgress cancel;
  cancel.cancel();
  EXPECT_TRUE(sweep(db, {"s0"}, SweepParameter::Skip, {0.1, 0.2}, SelectionOptions{}, cancel).empty());
}

TEST(AnimationScript, BlendsAcrossEachJunctionWithTheRecordedContinuations) {
  // Two long recordings; the selection jumps from the first to the second at frame 6.
  SelectionDatabase db = makeDb({std::vector<Phoneme>(12, AA), std::vector<Phoneme>(12, M)});
  SelectionResult sel;
  for (int t = 0; t < 12; ++t) {
    SelectedFrame f;
    f.sequence = t < 6 ? 0 : 1;
    f.frame = t;  // frame t of its recording
    f.entry = f.sequence * 12 + t;
    sel.path.push_back(f);
  }
  TransitionOptions o;
  o.minLen = 4, o.maxLen = 4;
  std::vector<ScriptFrame> s = makeAnimationScript(db, sel, o);
  ASSERT_EQ(s.size(), 12u);
  for (int t : {0, 1, 2, 3, 8, 9, 10, 11}) EXPECT_EQ(s[t].blend, -1) << t;
  // Frames 4, 5: the first recording, blending in the second's frames 4, 5 (before its start).
  EXPECT_EQ(s[4].main, 4);
  EXPECT_EQ(s[4].blend, 12 + 4);
  EXPECT_EQ(s[5].blend, 12 + 5);
  // Frames 6, 7: the second recording, the first played on (its frames 6, 7).
  EXPECT_EQ(s[6].main, 12 + 6);
  EXPECT_EQ(s[6].blend, 6);
  EXPECT_EQ(s[7].blend, 7);
  // The weight of the second recording rises steadily through the window: 1/8, 3/8, 5/8, 7/8.
  const float w4 = s[4].factor, w5 = s[5].factor, w6 = 1 - s[6].factor, w7 = 1 - s[7].factor;
  EXPECT_FLOAT_EQ(w4, 0.125f);
  EXPECT_FLOAT_EQ(w5, 0.375f);
  EXPECT_FLOAT_EQ(w6, 0.625f);
  EXPECT_FLOAT_EQ(w7, 0.875f);
  // Longer for a larger visual distance, bounded by maxlen; none inside a segment.
  o.minLen = 0, o.maxLen = 8, o.framesPerDistance = 0;
  for (const auto& f : makeAnimationScript(db, sel, o)) EXPECT_EQ(f.blend, -1);
  o.framesPerDistance = 100;
  int blended = 0;
  for (const auto& f : makeAnimationScript(db, sel, o)) blended += f.blend >= 0;
  EXPECT_EQ(blended, 6);  // 8 asked, but never past the middle of the 6-frame segments
  o.maxLen = -1;
  EXPECT_THROW(makeAnimationScript(db, sel, o), DataError);
}

// The goals of §3.3.10 on the virtual talent: a 100-sentence session (the built-in sentences,
// then GRID-grammar ones; 320x240 to keep the test near a minute and a half), its truth as the
// analysis, the model built; every sentence left out and made from the 99 others.
TEST(UnitSelectionOnTalent, LeaveOneOutFollowsTheRecordedMouthAndMakesEveryClosure) {
  test::TempDir dir;
  HeadModel head = buildGenericHead();
  TalentRecordOptions ro;
  ro.seed = 3;
  ro.width = 320, ro.height = 240;
  NullProgress np;
  const TalentModelReport made = createTalentModel(
      {dir / "s", dir / "m", head}, TalentModelOptions::virtualTalentTruth(talentSentences(100, 3), ro), np);
  ASSERT_EQ(made.recording->batch.done, 100);
  ASSERT_EQ(made.build.failed, 0) << made.build.summary();
  const SelectionDatabase db = SelectionDatabase::fromModel(ModelDatabase::open(dir / "m"));
  ASSERT_TRUE(db.hasAcoustics());
  SelectionOptions phonetic;  // the context means alone
  phonetic.acousticNeighbours = 0;
  for (const SelectionOptions& o : {SelectionOptions{}, phonetic}) {
    std::vector<LeaveOneOutResult> all;
    for (const auto& id : db.sequenceNames) all.push_back(leaveOneOut(db, id, o));
    const EvaluationReport sum = summarize(all);
    std::printf(
        "virtual talent, 100 sentences, each left out (%s): correlation %.3f, RMS %.2f mm, closures %d of %d, segment "
        "%.1f "
        "frames, target cost %.3f\n",
        o.acousticNeighbours ? "acoustic target" : "context means", sum.correlation, sum.rmsMm, sum.closuresHit,
        sum.closures, sum.segmentLength, sum.targetCost);
    EXPECT_EQ(sum.acousticTargets, o.acousticNeighbours ? 100 : 0);
    EXPECT_GE(sum.correlation, kTalentLooCorrelation);
    EXPECT_EQ(sum.closuresHit, sum.closures);
    EXPECT_GT(sum.closures, 100);
    EXPECT_GE(sum.segmentLength, kTalentSegmentFrames);
  }
}
