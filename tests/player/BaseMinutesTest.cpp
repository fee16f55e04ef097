// A model that keeps base-face crops for a few minutes of its recordings only
// (BuildModelOptions::baseMinutes, issue 30): the crops' sentences spread over the session, and
// the players draw base frames and the 3D head's texture from them alone.
#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/player/Preview.h"
#include "thead/player/Synthesize.h"
#include "thead/player/TalkingHead.h"
#include "thead/talent/RecordTalent.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

TEST(BaseMinutes, OnlyTheSentencesWithinTheMinutesKeepCropsAndThePlayersDrawFromThem) {
  test::TempDir dir;
  TalentRecordOptions ro;
  ro.width = 320, ro.height = 240, ro.fps = 25, ro.seed = 4;
  TalentModelOptions o = TalentModelOptions::virtualTalentTruth(talentSentences(8, 4), ro);
  o.grain = false;
  // About a third of the session's 8 sentences (each 2-3 s).
  o.build.baseMinutes = 7.0 / 60;
  NullProgress np;
  const HeadModel generic = buildGenericHead();
  createTalentModel({dir / "s", dir / "m", generic}, o, np);
  TalkingHead th = TalkingHead::open(dir / "m", generic);
  const ModelDatabase& db = th.database();
  const std::vector<ModelSentence> sentences = db.sentences();
  ASSERT_EQ(sentences.size(), 8u);
  const std::set<std::string> with = db.sentencesWithSamples(parts::kBase);
  ASSERT_GE(with.size(), 2u);
  ASSERT_LT(with.size(), sentences.size());
  // Spread over the session: some in its second half, and within the minutes.
  double seconds = 0;
  bool late = false;
  int64_t frames = 0;
  for (size_t i = 0; i < sentences.size(); ++i)
    if (with.count(sentences[i].id)) {
      seconds += static_cast<double>(sentences[i].frames) / sentences[i].fps;
      frames += sentences[i].frames;
      late = late || i >= sentences.size() / 2;
    }
  EXPECT_TRUE(late);
  EXPECT_LE(seconds, o.build.baseMinutes * 60 + 1.0 / ro.fps);
  for (const ModelPart& p : db.parts())
    if (p.name == parts::kBase) EXPECT_EQ(p.samples, frames);
  // The players: every base frame of a 2.5D synthesis, and the 3D head's texture, have crops.
  ASSERT_TRUE(th.hasBaseFace());
  EXPECT_TRUE(th.hasBaseCrop(th.frame(th.textureFrame())));
  EXPECT_TRUE(th.hasBaseCrop(th.frame(th.firstBaseFrame())));
  const AnimationPlan plan = planAnimation(th, SpeechInput::fromText("Place green by a now."), SynthesisOptions{});
  ASSERT_FALSE(plan.frames.empty());
  for (const PlayerFrame& f : plan.frames) ASSERT_TRUE(th.hasBaseCrop(th.frame(f.base))) << f.base;
  EXPECT_FALSE(makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD)->render(plan.frames.front()).empty());
  // A minute of base frames: many joins, each to a stretch with crops.
  for (int64_t id : chooseBaseFrames(th, 25 * 60, 25, 3)) ASSERT_TRUE(th.hasBaseCrop(th.frame(id))) << id;
  // A sentence left without crops cannot be compared with its recording: said so.
  const auto without =
      std::find_if(sentences.begin(), sentences.end(), [&](const ModelSentence& s) { return !with.count(s.id); });
  try {
    compareWithRecording(th, without->id, SelectionOptions{});
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("has no base-face crops"), std::string::npos) << e.what();
  }
}
