// The mask editor driven as a technician would: on a copy of the virtual talent's model (always)
// and of the GRID s1 model (when ../shared/data is there): browse, jump to the widest mouth,
// drag a point with the mouse (mirrored), undo, redo, a refused edit, fit to the samples, save,
// the model's undo restoring the old mask. Run as `masks_tests talent` or `masks_tests grid`;
// screenshots go to build/screenshots.
#include <QApplication>
#include <QCheckBox>
#include <QListWidget>
#include <QSlider>
#include <QTest>
#include <cmath>
#include <cstdio>

#include "AppFixtures.h"
#include "ContourView.h"
#include "MaskWindow.h"
#include "thead/database/ModelDatabase.h"
#include "thead/widgets/FrameView.h"

using namespace thead;
namespace fs = std::filesystem;

namespace {

constexpr double kMirrorToleranceMm = 1e-6;

class MaskTest : public QObject {
  Q_OBJECT
 public:
  explicit MaskTest(std::string which) : which_(std::move(which)) {}

 private:
  std::string which_;
  fs::path fixture_;

  void shoot(QWidget& w, const std::string& name) {
    QTest::qWait(50);
    const fs::path p = test::screenshotDir() / name;
    QVERIFY(w.grab().toImage().save(QString::fromStdString(p.string())));
    std::printf("screenshot: %s\n", p.c_str());
  }

  /// A copy of the fixture's model in tmp, for a test that saves to it.
  fs::path privateModel(test::TempDir& tmp) const {
    const fs::path m = tmp.path() / "m";
    test::copyFolder(fixture_ / "m", m);
    return m;
  }

  /// Where a contour point shows in the contour view (widget pixels).
  static QPoint widgetAt(app::MaskWindow& w, glm::dvec2 mm) {
    return w.contourView()->imageToWidget(w.toImage(mm)).toPoint();
  }

 private slots:
  void initTestCase() {
    qputenv("THEAD_NO_DIALOGS", "1");
    fixture_ = which_ == "grid" ? test::gridAppFixture() : test::talentAppFixture();
    if (fixture_.empty()) QSKIP("real data ../shared/data/grid/s1 is absent");
  }

  void browseEditSaveUndo() {
    test::TempDir tmp;
    const fs::path m = privateModel(tmp);
    app::MaskWindow w;
    w.openModel(m);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QCOMPARE(w.part(), std::string("mouth"));
    QVERIFY(w.mirror());  // on for the mouth
    const core::MaskCoverage before = w.coverage();
    std::printf("%s: %s, seam %.2f\n", which_.c_str(), before.summary("mouth").c_str(), w.seam());
    QVERIFY(std::isfinite(w.seam()));
    // Browse with the slider and the arrows; jump to the widest open mouth.
    auto* slider = w.findChild<QSlider*>("sample");
    slider->setValue(w.sampleCount() / 2);
    QCOMPARE(w.sample(), w.sampleCount() / 2);
    w.contourView()->setFocus();
    QTest::keyClick(&w, Qt::Key_Right);
    QCOMPARE(w.sample(), w.sampleCount() / 2 + 1);
    // Browse by sentence and by phoneme.
    const std::string lastSentence = w.sampleFrame().sentence;
    QVERIFY(w.showSentence(lastSentence));
    QCOMPARE(w.sampleFrame().sentence, lastSentence);
    QVERIFY2(w.nextOfPhoneme("b"), qPrintable(w.lastMessage()));
    QCOMPARE(w.sampleFrame().phoneme, core::Phoneme::B);
    const int firstB = w.sample();
    QVERIFY(w.nextOfPhoneme("b"));
    QVERIFY(w.sample() != firstB);  // the next one
    QCOMPARE(w.sampleFrame().phoneme, core::Phoneme::B);
    QVERIFY(!w.nextOfPhoneme("qq"));
    QVERIFY2(w.lastMessage().contains("not a phoneme"), qPrintable(w.lastMessage()));
    QVERIFY(!w.showSentence("no-such-sentence"));
    QVERIFY(w.jumpTo(app::MaskWindow::Extreme::WidestOpen));
    double widest = -1e9;
    for (const auto& f : core::ModelDatabase::open(m).frames())
      if (!f.discarded && std::isfinite(f.openingMm)) widest = std::max(widest, f.openingMm);
    QCOMPARE(w.sampleFrame().openingMm, widest);
    std::printf("the widest open mouth: %s frame %lld, %.1f mm\n", w.sampleFrame().sentence.c_str(),
                static_cast<long long>(w.sampleFrame().frame), widest);
    // Drag the outer contour's lowest point 4 image pixels down with the mouse: mirrored.
    const core::PartContours start = w.contours();
    size_t low = 0;
    for (size_t i = 0; i < start.outer.size(); ++i)
      if (start.outer[i].y < start.outer[low].y) low = i;
    size_t side = 0;  // a point off the axis, to see its mirror move
    for (size_t i = 0; i < start.outer.size(); ++i)
      if (start.outer[i].x > start.outer[side].x) side = i;
    const QPoint from = widgetAt(w, start.outer[side]);
    const QPoint to = from + QPoint(0, static_cast<int>(std::lround(4 * w.contourView()->zoom())));
    QTest::mousePress(w.contourView(), Qt::LeftButton, {}, from);
    QTest::mouseMove(w.contourView(), (from + to) / 2);
    QTest::mouseMove(w.contourView(), to);
    QTest::mouseRelease(w.contourView(), Qt::LeftButton, {}, to);
    const core::PartContours dragged = w.contours();
    QVERIFY2(dragged.outer != start.outer, qPrintable(w.lastMessage()));
    QVERIFY(dragged.outer[side].y < start.outer[side].y);  // down in the picture: lower in the head frame
    size_t partner = 0;
    for (size_t i = 0; i < start.outer.size(); ++i)
      if (start.outer[i].x < start.outer[partner].x) partner = i;
    double axis = 0;
    for (const auto& p : start.inner) axis += p.x;
    axis /= static_cast<double>(start.inner.size());
    QVERIFY(std::abs((dragged.outer[partner].x - axis) + (dragged.outer[side].x - axis)) < kMirrorToleranceMm);
    QVERIFY(std::abs(dragged.outer[partner].y - dragged.outer[side].y) < kMirrorToleranceMm);
    std::printf("dragged: %s\n", qPrintable(w.lastMessage()));
    // Undo, redo.
    QVERIFY(w.undo());
    QVERIFY(w.contours().outer == start.outer);
    QVERIFY(w.redo());
    QVERIFY(w.contours().outer == dragged.outer);
    // A refused edit: an inner point dragged outside the outer contour.
    glm::dvec2 far = start.outer[low];
    far.y -= 10;
    QVERIFY(!w.movePoint(core::MaskContour::Inner, 0, far));
    QVERIFY2(w.lastMessage().contains("refused"), qPrintable(w.lastMessage()));
    QVERIFY(w.contours().inner == dragged.inner);
    // Fit to the samples: it cuts no more lips than before.
    QVERIFY2(w.fitToSamples(), qPrintable(w.lastMessage()));
    std::printf("fitted: %s, seam %.2f\n", w.coverage().summary("mouth").c_str(), w.seam());
    QVERIFY(w.coverage().cutFrames.size() <= before.cutFrames.size());
    QVERIFY(w.contours().smooth);  // a few points on smooth curves
    // A point added by a double-click on the inner curve, halfway along its longest span.
    {
      const core::PartContours fitted = w.contours();
      const std::vector<glm::dvec2> curve = fitted.innerCurve();
      const size_t n = fitted.inner.size(), steps = core::PartContours::kCurveSteps;
      size_t longest = 0;
      for (size_t i = 0; i < n; ++i)
        if (glm::length(fitted.inner[(i + 1) % n] - fitted.inner[i]) >
            glm::length(fitted.inner[(longest + 1) % n] - fitted.inner[longest]))
          longest = i;
      const QPoint mid = widgetAt(w, curve[longest * steps + steps / 2]);
      QTest::mouseDClick(w.contourView(), Qt::LeftButton, {}, mid);
      QCOMPARE(w.contours().inner.size(), fitted.inner.size() + 1);
      QVERIFY(w.undo());
      QVERIFY(w.contours() == fitted);
    }
    // The smooth box: polygons, an edit undone as any other.
    auto* smoothBox = w.findChild<QCheckBox*>("smooth");
    QVERIFY(smoothBox && smoothBox->isChecked());
    QTest::mouseClick(smoothBox, Qt::LeftButton);
    QVERIFY2(!w.contours().smooth, qPrintable(w.lastMessage()));
    QVERIFY(w.undo());
    QVERIFY(w.contours().smooth && smoothBox->isChecked());
    if (!w.coverage().cutFrames.empty()) {  // a cut sample is a click away
      w.cutList()->setCurrentRow(0);
      emit w.cutList()->itemClicked(w.cutList()->item(0));
      QCOMPARE(w.sampleFrame().id, w.coverage().cutFrames.front());
    }
    // A sentence played through the edited (unsaved) mask.
    QVERIFY2(w.playSentence(which_ == "grid" ? "bin blue at f two now" : "Bob bought a big blue bag."),
             qPrintable(w.lastMessage()));
    QVERIFY(w.playingSentence());
    QTRY_VERIFY_WITH_TIMEOUT(!w.playingSentence(), 15000);
    std::printf("played a sentence through the edited mask: %d of %d frames shown\n", w.playedFrames(),
                w.sentenceFrames());
    QVERIFY(w.playedFrames() > w.sentenceFrames() / 2);
    QVERIFY(!w.blendView()->image().isNull());
    w.setCheckerboard(true);
    shoot(w, "masks-" + which_ + ".png");
    // Save: a database edit; the model reopened draws with it; its undo restores the old mask.
    const fs::path oldPng = core::ModelDatabase::open(m).mask("mouth")->png;
    QVERIFY2(w.save(), qPrintable(w.lastMessage()));
    QVERIFY(!w.unsaved());
    const auto saved = core::ModelDatabase::open(m).mask("mouth");
    QVERIFY(saved->png != oldPng);
    QVERIFY(saved->contours.inner == w.contours().inner);
    QVERIFY2(w.undoSaved(), qPrintable(w.lastMessage()));
    QCOMPARE(core::ModelDatabase::open(m).mask("mouth")->png, oldPng);
    QVERIFY(w.contours().outer == start.outer);
    // An eye: its mask checked against the lids, the blink a jump away, a fit that holds them.
    QVERIFY2(w.setPart("eye-left"), qPrintable(w.lastMessage()));
    QVERIFY(!w.mirror());  // off for an eye
    QCOMPARE(w.coverage().feature, std::string("lids"));
    QVERIFY(w.coverage().checked > 0);
    QVERIFY(w.jumpTo(app::MaskWindow::Extreme::Blink));
    const core::MaskCoverage eyeBefore = w.coverage();
    QVERIFY2(w.fitToSamples(), qPrintable(w.lastMessage()));
    std::printf("eye-left: %s -> %s\n", eyeBefore.summary("eye-left").c_str(),
                w.coverage().summary("eye-left").c_str());
    QCOMPARE(w.coverage().cutFrames.size(), static_cast<size_t>(w.coverage().outsideView));
    shoot(w, "masks-eye-" + which_ + ".png");
  }

  void seesAMaskSavedByAnotherProgram() {
    // thead db masks --import (or a second editor) saves the mouth mask while this one shows it.
    test::TempDir tmp;
    const fs::path m = privateModel(tmp);
    app::MaskWindow w;
    w.openModel(m);
    w.show();
    QVERIFY(!w.contours().inner.empty());
    auto scaled = [](core::PartContours c, double k) {
      glm::dvec2 mid(0);
      for (const auto& p : c.outer) mid += p / static_cast<double>(c.outer.size());
      for (auto* v : {&c.inner, &c.outer})
        for (auto& p : *v) p = mid + k * (p - mid);
      return c;
    };
    const core::PartContours theirs = scaled(w.contours(), 0.97);
    core::ModelDatabase other = core::ModelDatabase::open(m);
    other.setMask("mouth", theirs, "saved by another program");
    QTRY_VERIFY_WITH_TIMEOUT(w.lastMessage().contains("another program changed the mouth mask: shown"),
                             5 * app::MaskWindow::kOutsideCheckMs);
    QVERIFY(w.contours() == theirs);
    QVERIFY(!w.unsaved());
    // With an edit of its own not saved, the editor keeps it and says so.
    const core::PartContours mine = scaled(theirs, 0.98);
    QVERIFY(w.apply(mine, "an edit"));
    QVERIFY(w.unsaved());
    other.setMask("mouth", scaled(theirs, 1.01), "saved again by another program");
    QTRY_VERIFY_WITH_TIMEOUT(w.lastMessage().contains("your unsaved edit stays"), 5 * app::MaskWindow::kOutsideCheckMs);
    std::printf("%s: %s\n", which_.c_str(), w.lastMessage().toUtf8().constData());
    QVERIFY(w.contours() == mine);
    QVERIFY2(w.save(), qPrintable(w.lastMessage()));
    QVERIFY(core::ModelDatabase::open(m).mask("mouth")->contours == mine);
    QCOMPARE(core::ModelDatabase::open(m).history().size(), other.history().size());
  }

  void badInputIsAClearError() {
    app::MaskWindow w;
    QVERIFY(!w.setPart("mouth"));
    QVERIFY2(w.lastMessage().contains("open a model"), qPrintable(w.lastMessage()));
    try {
      w.openModel(fixture_ / "no-such-model");
      QFAIL("no error");
    } catch (const core::Error& e) {
      QVERIFY(std::string(e.what()).find("not a model folder") != std::string::npos);
    }
    w.openModel(fixture_ / "m");
    QVERIFY(!w.setPart("nose"));
    QVERIFY(w.lastMessage().contains("nose"));
    QCOMPARE(w.part(), std::string("mouth"));  // still the mouth
    const core::PartContours before = w.contours();
    core::PartContours two = before;
    two.inner.resize(2);
    QVERIFY(!w.apply(two, "cut the inner contour to two points"));
    QVERIFY(w.lastMessage().contains("3 points"));
    QVERIFY(w.contours().inner == before.inner);
  }
};

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  const std::string which = argc > 1 ? argv[1] : "talent";
  MaskTest t(which);
  std::vector<char*> args = {argv[0]};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  return QTest::qExec(&t, static_cast<int>(args.size()), args.data());
}

#include "MaskTest.moc"
