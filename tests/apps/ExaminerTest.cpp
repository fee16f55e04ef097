// The examiner driven as a technician would: keys and mouse on the window. On the virtual
// talent (always) and on the GRID s1 session (when ../shared/data is there). Run as
// `examiner_tests talent` or `examiner_tests grid`; screenshots go to build/screenshots.
#include <QApplication>
#include <QLineEdit>
#include <QListWidget>
#include <QPushButton>
#include <QTest>
#include <QUndoStack>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "AppFixtures.h"
#include "ExaminerWindow.h"
#include "thead/labels/LabelEdit.h"
#include "thead/labels/LabelFormat.h"
#include "thead/widgets/FrameView.h"
#include "thead/widgets/TimelineView.h"

using namespace thead;
namespace fs = std::filesystem;

namespace {

constexpr double kDragToleranceS = 0.004;  // a dragged boundary lands within 2 px of the mouse (500 px/s)
constexpr double kPointTolerancePx = 1.0;  // a clicked feature point, against the image position clicked

/// The first phone boundary strictly inside the recording that the view shows, with room to
/// move it by +-20 ms.
std::optional<core::Seconds> movableBoundary(const core::LabelTimeline& tl, core::TimeRange visible) {
  const core::Tier* p = tl.phones();
  for (size_t i = 1; i < p->intervals.size(); ++i) {
    const auto& a = p->intervals[i - 1];
    const auto& b = p->intervals[i];
    if (a.range.end == b.range.begin && a.range.duration().count() > 0.05 && b.range.duration().count() > 0.05 &&
        visible.contains(b.range.begin))
      return b.range.begin;
  }
  return std::nullopt;
}

class ExaminerTest : public QObject {
  Q_OBJECT
 public:
  explicit ExaminerTest(std::string which) : which_(std::move(which)) {}

 private:
  std::string which_;
  test::TempDir dir_;
  fs::path session_, fixture_;

  void shoot(QWidget& w, const std::string& name) {
    const fs::path p = test::screenshotDir() / name;
    const QImage img = w.grab().toImage();
    QVERIFY(img.save(QString::fromStdString(p.string())));
    std::printf("screenshot: %s\n", p.c_str());
  }

 private slots:
  void initTestCase() {
    qputenv("THEAD_NO_DIALOGS", "1");
    const fs::path fixture = which_ == "grid" ? test::gridAppFixture() : test::talentAppFixture();
    if (fixture.empty()) QSKIP("real data ../shared/data/grid/s1 is absent");
    fixture_ = fixture;
    session_ = dir_ / "s";
    test::copyFolder(fixture / "s", session_);
  }

  void navigatesByFramePhonemeWordAndSentence() {
    app::ExaminerWindow w;
    const auto t0 = std::chrono::steady_clock::now();
    w.openSession(session_);
    const double openS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    w.show();
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    QVERIFY(w.sentenceCount() >= 3);
    QCOMPARE(w.sentenceIndex(), 0);
    QCOMPARE(w.frame(), int64_t(0));
    QVERIFY(!w.frameView()->image().isNull());
    QTest::keyClick(&w, Qt::Key_Right);
    QTest::keyClick(&w, Qt::Key_Right);
    QCOMPARE(w.frame(), int64_t(2));
    QTest::keyClick(&w, Qt::Key_Left);
    QCOMPARE(w.frame(), int64_t(1));
    // Ctrl+Right: the start of the next phone; Alt+Right: of the next word.
    const core::Tier* phones = w.labels().phones();
    QVERIFY(phones && phones->intervals.size() > 3);
    QTest::keyClick(&w, Qt::Key_Right, Qt::ControlModifier);
    const double t1 = w.time().count();
    bool atPhone = false;
    for (const auto& iv : phones->intervals) atPhone = atPhone || std::abs(iv.range.begin.count() - t1) < 1e-9;
    QVERIFY2(atPhone, "Ctrl+Right lands on a phone start");
    QTest::keyClick(&w, Qt::Key_Right, Qt::ControlModifier);
    QVERIFY(w.time().count() > t1);
    QTest::keyClick(&w, Qt::Key_Right, Qt::AltModifier);
    const core::Tier* words = w.labels().words();
    QVERIFY(words);
    bool atWord = false;
    for (const auto& iv : words->intervals)
      atWord = atWord || std::abs(iv.range.begin.count() - w.time().count()) < 1e-9;
    QVERIFY2(atWord, "Alt+Right lands on a word start");
    // The frame follows the cursor: the one at video time t + offset.
    QCOMPARE(w.frame(), static_cast<int64_t>(std::floor((w.time() + w.offset()).count() * w.fps() + 1e-9)));
    // The analysis overlays are drawn on the frame.
    auto tStep = std::chrono::steady_clock::now();
    for (int i = 0; i < 10; ++i) QTest::keyClick(&w, Qt::Key_Right);
    const double frameS = std::chrono::duration<double>(std::chrono::steady_clock::now() - tStep).count() / 10;
    tStep = std::chrono::steady_clock::now();
    QTest::keyClick(&w, Qt::Key_PageDown);
    const double sentenceS = std::chrono::duration<double>(std::chrono::steady_clock::now() - tStep).count();
    std::printf("%s: %d sentences; open %.2f s, a frame step %.1f ms, the next sentence %.0f ms\n", which_.c_str(),
                w.sentenceCount(), openS, 1000 * frameS, 1000 * sentenceS);
    QCOMPARE(w.sentenceIndex(), 1);
    QTest::keyClick(&w, Qt::Key_PageUp);
    QCOMPARE(w.sentenceIndex(), 0);
    // Space plays the audio around the cursor (or says there is no output device).
    QTest::keyClick(&w, Qt::Key_Space);
    QVERIFY(w.lastPlayed().has_value());
    QVERIFY(w.lastPlayed()->contains(w.time()));
    // For the picture: the first plosive's burst, with a plosive sentence shown.
    for (int i = 0; i < w.sentenceCount(); ++i) {
      w.selectSentence(i);
      if (w.plosives().medianOffset) break;
    }
    for (const auto& p : w.plosives().plosives)
      if (p.offset()) {
        w.setTime(*p.burst);
        break;
      }
    QTest::qWait(50);
    shoot(w, "examiner-" + which_ + ".png");
  }

  void measuresThePlosivesAndSavesTheOffset() {
    app::ExaminerWindow w;
    w.openSession(session_);
    // The first sentence with a measured plosive.
    int found = -1;
    for (int i = 0; i < w.sentenceCount() && found < 0; ++i) {
      w.selectSentence(i);
      if (w.plosives().medianOffset) found = i;
    }
    QVERIFY2(found >= 0, "a plosive is measured in some sentence");
    const core::Seconds median = *w.plosives().medianOffset;
    std::printf("%s: %d of %zu plosives measured, median offset %.1f ms\n", w.item().id.c_str(), w.plosives().measured,
                w.plosives().plosives.size(), 1000 * median.count());
    w.setSentenceOffset(median);
    QCOMPARE(w.offset().count(), median.count());
    const core::Session s = core::Session::open(session_);
    QVERIFY(s.find(w.item().id)->avOffset.has_value());
    QCOMPARE(s.find(w.item().id)->avOffset->count(), median.count());
    // The session-wide offset from every sentence's plosives.
    auto all = w.setSessionOffsetFromAll();
    QVERIFY(all.has_value());
    QCOMPARE(core::Session::open(session_).avOffset().count(), all->count());
    w.setSentenceOffset(std::nullopt);
    QCOMPARE(w.offset().count(), all->count());
    // A save that fails says why, never "(saved)", and the offset stays the one the file has.
    const fs::path manifest = session_ / core::Session::kManifestName, kept = session_ / "session.json.kept";
    fs::rename(manifest, kept);
    fs::create_directories(manifest / "blocker");  // the manifest can't be replaced now, even by root
    w.setSentenceOffset(median + core::Seconds(0.02));
    QVERIFY2(!w.lastMessage().contains("saved"), qPrintable(w.lastMessage()));
    QCOMPARE(w.offset().count(), all->count());
    fs::remove_all(manifest);
    fs::rename(kept, manifest);
  }

  void dragsABoundaryUndoesRelabelsSavesAndFindsItAfterReopening() {
    fs::path labelsFile;
    std::string id;
    core::Seconds from{0.0}, to{0.0};
    {
      app::ExaminerWindow w;
      w.openSession(session_);
      w.show();
      w.activateWindow();
      QVERIFY(QTest::qWaitForWindowActive(&w));
      id = w.item().id;
      labelsFile = w.item().labels;
      w.stepPhone(1);  // past the leading silence
      w.stepPhone(1);
      widgets::TimelineView* tv = w.timelineView();
      auto b = movableBoundary(w.labels(), tv->visibleRange());
      QVERIFY(b.has_value());
      from = *b;
      // Drag it 15 ms later with the mouse (phones are the first row).
      const double pxPerS = tv->width() / tv->visibleRange().duration().count();
      const int x0 = static_cast<int>(std::lround(tv->xOf(from))),
                x1 = x0 + static_cast<int>(std::lround(0.015 * pxPerS));
      QTest::mousePress(tv, Qt::LeftButton, {}, QPoint(x0, 10));
      QTest::mouseMove(tv, QPoint(x1, 10));
      QTest::mouseRelease(tv, Qt::LeftButton, {}, QPoint(x1, 10));
      QCOMPARE(w.undoStack()->count(), 1);
      bool there = false;
      for (core::Seconds e : core::boundaries(*w.labels().phones()))
        if (std::abs((e - from).count() - 0.015) < kDragToleranceS + 1.0 / pxPerS) there = true, to = e;
      QVERIFY2(there, "the boundary moved about 15 ms");
      QVERIFY(w.modified());
      // Undo and redo with the keys.
      QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
      QVERIFY(!w.modified());
      bool back = false;
      for (core::Seconds e : core::boundaries(*w.labels().phones())) back = back || e == from;
      QVERIFY(back);
      QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
      QVERIFY(w.modified());
      // Retype the label of the phone after the boundary: double-click, type, Enter.
      const auto* iv = w.labels().phones()->intervalAt(to + core::Seconds(0.01));
      QVERIFY(iv);
      const std::string oldText = iv->text;
      QTest::mouseDClick(tv, Qt::LeftButton, {}, QPoint(static_cast<int>(tv->xOf(to + core::Seconds(0.02))), 10));
      auto* ed = tv->findChild<QLineEdit*>("labelEditor");
      QVERIFY(ed);
      ed->setText(oldText == "aa" ? "ae" : "aa");
      QTest::keyClick(ed, Qt::Key_Return);
      QCOMPARE(w.undoStack()->count(), 2);
      QVERIFY(w.labels().phones()->intervalAt(to + core::Seconds(0.01))->text != oldText);
      QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);  // keep the old label
      QCOMPARE(w.labels().phones()->intervalAt(to + core::Seconds(0.01))->text, oldText);
      // An impossible drag (across the next boundary) changes nothing and says why.
      const int before = w.undoStack()->index();
      QVERIFY(!w.moveBoundary("phones", to, to + core::Seconds(5.0)));
      QCOMPARE(w.undoStack()->index(), before);
      QVERIFY(!w.lastMessage().isEmpty());
      // Save (Ctrl+S) and export a TextGrid.
      QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
      QVERIFY(!w.modified());
      w.exportTextGrid(dir_ / "export.TextGrid");
      const core::LabelTimeline exported = core::readLabels(dir_ / "export.TextGrid");
      QVERIFY(exported.phones() && exported.words());
      QCOMPARE(exported.phones()->intervals.size(), w.labels().phones()->intervals.size());
    }
    // Reopened: the moved boundary is in the session's label file.
    app::ExaminerWindow again;
    again.openSession(session_);
    QCOMPARE(again.item().id, id);
    bool saved = false;
    for (core::Seconds e : core::boundaries(*again.labels().phones()))
      saved = saved || std::abs((e - to).count()) < 1e-5;
    QVERIFY2(saved, "the saved boundary is there after reopening");
    bool old = false;
    for (core::Seconds e : core::boundaries(*core::readLabels(labelsFile).phones()))
      old = old || std::abs((e - from).count()) < 1e-6;
    QVERIFY(!old);
  }

  void editsTheTrainingFile() {
    app::ExaminerWindow w;
    w.openSession(session_);
    w.show();
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    QTest::keyClick(&w, Qt::Key_Right);  // frame 1: not marked yet
    const size_t marked = w.training().frames.size(), regions = w.training().regions.size();
    w.markFrame();
    QCOMPARE(w.training().frames.size(), marked + 1);
    const auto& m = w.training().frames.back();
    QVERIFY(!m.points.empty());
    const std::string name = m.points.front().first;
    // Set the point by a click on the frame.
    w.setTrainingClick(app::TrainingClick::SetPoint);
    w.selectTrainingPoint(name);
    widgets::FrameView* fv = w.frameView();
    const QPointF target(m.points.front().second.x + 3, m.points.front().second.y - 2);
    QTest::mouseClick(fv, Qt::LeftButton, {}, fv->imageToWidget(target).toPoint());
    const glm::dvec2 got = w.training().frames.back().points.front().second;
    std::printf("point %s: clicked at (%.1f, %.1f), set to (%.1f, %.1f); %s\n", name.c_str(), target.x(), target.y(),
                got.x, got.y, w.lastMessage().toStdString().c_str());
    QVERIFY2(std::abs(got.x - target.x()) <= kPointTolerancePx && std::abs(got.y - target.y()) <= kPointTolerancePx,
             "the point is where the click was");
    // A lips sample by a click; undo takes it back, redo again.
    w.setTrainingClick(app::TrainingClick::SampleLips);
    QTest::mouseClick(fv, Qt::LeftButton, {}, fv->imageToWidget(target).toPoint());
    QCOMPARE(w.training().regions.size(), regions + 1);
    QCOMPARE(w.training().regions.back().colourClass, std::string("lips"));
    w.undoStack()->undo();
    QCOMPARE(w.training().regions.size(), regions);
    w.undoStack()->redo();
    // Removing the frame's marks takes the mark and its sample; undo brings both back.
    w.unmarkFrame();
    QCOMPARE(w.training().frames.size(), marked);
    QCOMPARE(w.training().regions.size(), regions);
    w.undoStack()->undo();
    QCOMPARE(w.training().frames.size(), marked + 1);
    QVERIFY(w.save());
    const core::AnalysisTraining back = core::AnalysisTraining::read(session_ / "analysis-training.json");
    QCOMPARE(back.frames.size(), marked + 1);
    QCOMPARE(back.regions.size(), regions + 1);
  }

  void checksTheTrainingWhereItIsMade() {
    // The fixture's training as it was (editsTheTrainingFile saved a mark and a sample).
    fs::copy_file(fixture_ / "s" / "analysis-training.json", session_ / "analysis-training.json",
                  fs::copy_options::overwrite_existing);
    app::ExaminerWindow w;
    w.openSession(session_);
    w.show();
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    auto* button = w.findChild<QPushButton*>("checkTrainingButton");
    auto* list = w.findChild<QListWidget*>("trainingCheck");
    QVERIFY(button && list);
    QTest::mouseClick(button, Qt::LeftButton);
    QVERIFY2(w.trainingCheck().has_value(), w.lastMessage().toStdString().c_str());
    const core::TrainingCheckReport r = *w.trainingCheck();
    QCOMPARE(r.frames.size(), w.training().frames.size());
    for (const auto& f : r.frames) {
      std::printf("%s\n", f.summary().c_str());
      QVERIFY2(f.found, f.summary().c_str());
    }
    for (const auto& line : r.findings) std::printf("finding: %s\n", line.c_str());
    QVERIFY(list->count() >= static_cast<int>(r.frames.size()));
    // Return on a marked frame's line shows that frame.
    const core::MarkedFrameCheck& last = r.frames.back();
    list->setCurrentRow(static_cast<int>(r.frames.size()) - 1);
    QTest::keyClick(list, Qt::Key_Return);
    QCOMPARE(w.item().id, last.sentence);
    QCOMPARE(w.frame(), last.frame);
    // A lips sample on the cheek (half-way from the mouth corner to the eye's outer corner): the
    // list says the training changed; checked again, it is told with what to fix.
    const core::AnalysisTraining::MarkedFrame* m = nullptr;
    for (const auto& f : w.training().frames)
      if (f.sentence == last.sentence && f.frame == last.frame) m = &f;
    QVERIFY(m);
    glm::dvec2 corner(0.0), eye(0.0);
    for (const auto& [name, at] : m->points) {
      if (name == core::landmarks::kMouthLeft) corner = at;
      if (name == core::landmarks::kEyeLeftOuter) eye = at;
    }
    const glm::dvec2 cheek = 0.5 * (corner + eye);
    w.setTrainingClick(app::TrainingClick::SampleLips);
    widgets::FrameView* fv = w.frameView();
    QTest::mouseClick(fv, Qt::LeftButton, {}, fv->imageToWidget(QPointF(cheek.x, cheek.y)).toPoint());
    QVERIFY(!w.trainingCheck().has_value());
    QVERIFY(list->item(0)->text().contains("changed"));
    QTest::mouseClick(button, Qt::LeftButton);
    QVERIFY(w.trainingCheck().has_value());
    bool told = false;
    for (const auto& line : w.trainingCheck()->findings) {
      std::printf("finding: %s\n", line.c_str());
      told = told || (line.find("lips rectangle") != std::string::npos && line.find("skin") != std::string::npos);
    }
    QVERIFY2(told, "the lips sample on the cheek is told");
    QVERIFY(w.lastMessage().contains("to fix"));
    shoot(w, "examiner-training-check-" + which_ + ".png");
    w.undoStack()->undo();  // nothing saved
  }

  void opensOneRecordingAlone() {
    const core::Session s = core::Session::open(session_);
    const core::Sentence& st = s.sentences()[0];
    app::ExaminerWindow w;
    w.openFiles(s.resolve(st.video), st.audio.empty() ? fs::path() : s.resolve(st.audio), s.resolve(st.labels));
    QCOMPARE(w.sentenceCount(), 1);
    QVERIFY(!w.frameView()->image().isNull());
    QVERIFY(w.labels().phones() != nullptr);
    w.stepPhone(1);
    QVERIFY(w.time().count() > 0);
    // No session: an offset cannot be saved, and says so.
    w.setSentenceOffset(core::Seconds(0.01));
    QVERIFY(w.lastMessage().contains("session"));
    QCOMPARE(w.offset().count(), 0.0);
  }

  void badInputIsAClearErrorAndNothingIsLost() {
    app::ExaminerWindow w;
    try {
      w.openSession(dir_ / "no-such-session");
      QFAIL("no error");
    } catch (const core::Error& e) {
      QVERIFY(std::string(e.what()).find("session.json") != std::string::npos ||
              std::string(e.what()).find("manifest") != std::string::npos);
    }
    // A broken label file: the sentence says so and the window stays on the good one.
    const fs::path copy = dir_ / "broken";
    test::copyFolder(session_, copy);
    const core::Session s = core::Session::open(copy);
    test::writeBytes(s.resolve(s.sentences()[1].labels), "this is not a label file\n");
    w.openSession(copy);
    QCOMPARE(w.sentenceIndex(), 0);
    QVERIFY(!w.selectSentence(1));
    QCOMPARE(w.sentenceIndex(), 0);
    QVERIFY(!w.lastMessage().isEmpty());
    std::printf("broken labels: %s\n", w.lastMessage().toStdString().c_str());
  }
};

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  const std::string which = argc > 1 ? argv[1] : "talent";
  ExaminerTest t(which);
  std::vector<char*> args = {argv[0]};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  return QTest::qExec(&t, static_cast<int>(args.size()), args.data());
}

#include "ExaminerTest.moc"
