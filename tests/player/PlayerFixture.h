#pragma once
// The player tests' virtual talent: a model built once per build folder (test::cachedFixture),
// opened by each test process.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/base/Progress.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/player/TalkingHead.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

namespace thead::test {

using core::DataError;
using core::HeadModel;
using core::NullProgress;
using core::TalentModelOptions;
using core::TalentRecordOptions;
using core::TalkingHead;

/// A 640x480 virtual-talent model of 12 sentences and a smile with the truth as analysis (v3: the
/// frames' sound stored; v4: the mouth part down past the chin; v5: its grain measured; v6: bicubic samples; v7: the
/// recordings' light; v11: catalog version 3). CTest runs each test in its own process: the first one builds it under
/// the build folder (atomically, under a lock), the others open it.
struct Fixture {
  test::TempDir dir;  // what the tests write
  HeadModel head = core::buildGenericHead();
  std::filesystem::path session, model;
  std::unique_ptr<TalkingHead> th;
  Fixture() {
    const std::filesystem::path cache = cachedFixture("player-talent-v11", [&](const std::filesystem::path& work) {
      TalentRecordOptions ro;
      ro.seed = 11;
      NullProgress np;
      std::vector<std::string> sentences = core::talentSentences(12, 11);
      sentences.push_back("Expr(mouth, smile_1, 1500, 100)");  // an expression, recorded as such (§3.4.6)
      const auto made = core::createTalentModel({work / "s", work / "m", head},
                                                TalentModelOptions::virtualTalentTruth(sentences, ro), np);
      if (made.recording->batch.done != 13) throw DataError("recording failed");
    });
    session = cache / "s", model = cache / "m";
    th = std::make_unique<TalkingHead>(TalkingHead::open(model, head));
  }
};

inline Fixture& fixture() {
  static Fixture f;
  return f;
}

}  // namespace thead::test
