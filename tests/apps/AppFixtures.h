#pragma once
// What the app tests open: a virtual-talent session (labels = truth, analysis = truth, training
// from the truth) with its model, and the GRID s1 session imported, labelled by the aligner,
// analysed with the hand-marked training file and built into a model. Each is built once under the build folder
// (atomically, under a lock: CTest runs the tests in parallel processes); a test works on a copy.
#include <filesystem>
#include <string>

#include "GridSession.h"
#include "TestSupport.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/database/BuildModel.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/speech/LabelSession.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

namespace thead::test {

/// s/: three talent sentences at 320x240 with b, p and m; m/: their model.
inline std::filesystem::path talentAppFixture() {
  return cachedFixture("apps-talent-v9", [](const std::filesystem::path& work) {
    core::TalentRecordOptions ro;
    ro.width = 320, ro.height = 240, ro.seed = 5;
    core::NullProgress np;
    const core::HeadModel head = core::buildGenericHead();
    const auto made = core::createTalentModel(
        {work / "s", work / "m", head},
        core::TalentModelOptions::virtualTalentTruth(
            {"Bob bought a big blue bag.", "Peter picked a peck of pickled peppers.", "My mum made more jam."}, ro),
        np);
    if (made.recording->batch.done != 3) throw core::DataError("recording the talent failed");
    const core::Session s = core::Session::open(work / "s");
    core::trainingFromTruth(s, 2).write(s.trainingFile());  // for the examiner's training dock
  });
}

/// s/: the whole GRID s1 session (400 sentences), labelled and analysed; m/: its model. Empty
/// when ../shared/data/grid/s1 is absent. (About 3.5 minutes on 2 cores, once.)
inline std::filesystem::path gridAppFixture() {
  const std::filesystem::path grid = sharedDataPath("grid/s1");
  if (grid.empty()) return {};
  return cachedFixture("apps-grid-v9", [&](const std::filesystem::path& work) {
    core::NullProgress np;
    core::importRecordings(grid, work / "s", core::ImportOptions{core::ImportLayout::Grid}, np);
    core::Session s = core::Session::open(work / "s");
    core::labelSession(s, core::LabelSessionOptions{}, np);
    core::AnalysisTraining tr = core::AnalysisTraining::read(sourceDir() / "resources/talents/grid-s1-training.json");
    tr.write(work / "s" / "analysis-training.json");
    tr.sampleRegions(s);
    const core::HeadModel head = core::buildGenericHead();
    const core::FaceModel fm = core::FaceModel::train(tr, head.landmarkPositions(core::poseFeatures()));
    const core::CameraIntrinsics cam = core::CameraIntrinsics::talentDefault(360, 288);
    core::analyzeSession(s, fm, cam, core::BatchOptions{}, np);
    core::buildModel({s, cam, head, core::defaultMaskContours(head), work / "m"}, core::BuildModelOptions{}, np);
  });
}

/// The face model of a session of the GRID fixture, trained from its training file as `thead
/// analyze` does (for analysing what the tests render).
inline core::FaceModel gridFixtureFaceModel(const core::Session& s, const core::HeadModel& head,
                                            const core::CameraIntrinsics& camera) {
  core::AnalysisTraining tr = core::AnalysisTraining::read(s.trainingFile());
  tr.sampleRegions(s);
  core::NullProgress np;
  return core::trainSessionFaceModel({s, tr, head.landmarkPositions(core::poseFeatures()), camera},
                                     core::RecordedKernelOptions{}, np)
      .model;
}

/// A copy of a fixture's folder to edit.
inline void copyFolder(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::filesystem::copy(from, to, std::filesystem::copy_options::recursive);
}

/// Where tests leave screenshots for people to look at: build/screenshots.
inline std::filesystem::path screenshotDir() {
  const std::filesystem::path d = std::filesystem::path(THEAD_BINARY_DIR) / "screenshots";
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace thead::test
