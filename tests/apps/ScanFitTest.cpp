// The scan fitter driven as a technician would: on a synthetic scan with known truth (always)
// and on the Cyberware scan (when ../shared/data is there): open, place every landmark by
// clicking its place on the scan, fit, read the residuals, undo and redo, save, reopen, `thead
// model check` the result; the proposals accepted in one click; a bad file a message, the window
// still working. Run as `scanfit_tests synthetic` or `scanfit_tests cyberware`; screenshots go to
// build/screenshots.
#include <QApplication>
#include <QComboBox>
#include <QPushButton>
#include <QTableWidget>
#include <QTest>
#include <cstdio>

#include "AppFixtures.h"
#include "ScanFitWindow.h"
#include "SceneView.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/mesh/ScanIo.h"
#include "thead/mesh/SyntheticScan.h"
#include "thead/widgets/Messages.h"

using namespace thead;
namespace fs = std::filesystem;

namespace {

// Clicked landmarks land on the scan point nearest the click, a little off the truth: the fit's
// face distance stays near the noise (0.5 mm); measured 0.45-0.5 for the synthetic scan.
constexpr double kSyntheticMeanMm = 0.7;
constexpr double kCyberwareMeanMm = 1.0;  // measured 0.54 from the proposals

class ScanFitTest : public QObject {
  Q_OBJECT
 public:
  explicit ScanFitTest(std::string which) : which_(std::move(which)) {}

 private:
  std::string which_;
  test::TempDir tmp_;
  fs::path scanFile_;
  std::vector<mesh::LandmarkPair> truth_;

  void shoot(QWidget& w, const std::string& name) {
    QTest::qWait(50);
    const fs::path p = test::screenshotDir() / name;
    QVERIFY(w.grab().toImage().save(QString::fromStdString(p.string())));
    std::printf("screenshot: %s\n", p.c_str());
  }

  /// Clicks the landmark's row, then its place on the scan view.
  void clickLandmark(app::ScanFitWindow& w, int row, const glm::dvec3& at) {
    QTableWidget* t = w.landmarkTable();
    const QRect cell = t->visualItemRect(t->item(row, 0));
    QTest::mouseClick(t->viewport(), Qt::LeftButton, {}, cell.center());
    QCOMPARE(w.selectedLandmark(), row);
    auto px = w.scanView()->project(at);
    QVERIFY(px.has_value());
    QTest::mouseClick(w.scanView(), Qt::LeftButton, {}, px->toPoint());
  }

 private slots:
  void initTestCase() {
    qputenv("THEAD_NO_DIALOGS", "1");
    if (which_ == "cyberware") {
      scanFile_ = test::sharedDataPath("scans/fran_cut.vtk");
      if (scanFile_.empty()) QSKIP("real data ../shared/data/scans/fran_cut.vtk is absent");
      return;
    }
    mesh::SyntheticScanOptions o;
    o.seed = 11;
    o.targetPoints = 60000;
    o.maxTiltDeg = 20;  // about upright, as scanners write heads
    const auto s = mesh::makeSyntheticScan(mesh::readHeadModel(mesh::genericHeadModelDir()), o);
    scanFile_ = tmp_ / "synthetic.ply";
    mesh::writeScan(s.scan, scanFile_);
    truth_ = s.pairs;
  }

  void placeByClicksFitUndoSaveReopen() {
    if (which_ != "synthetic") return;  // the clicked fit runs on the synthetic scan, whose truth is known
    app::ScanFitWindow w;
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.openScan(scanFile_);
    QTest::qWait(50);
    for (int row = 0; row < int(w.landmarkNames().size()); ++row) {
      const auto& name = w.landmarkNames()[size_t(row)];
      auto it = std::find_if(truth_.begin(), truth_.end(), [&](const auto& p) { return p.name == name; });
      QVERIFY(it != truth_.end());
      // The technician clicks the surface where the landmark is: the scan point nearest it (a
      // hole may have taken the very place).
      const auto& pts = w.scan().scan.points;
      size_t nearest = 0;
      for (size_t i = 1; i < pts.size(); ++i)
        if (glm::length(glm::dvec3(pts[i]) - it->scan) < glm::length(glm::dvec3(pts[nearest]) - it->scan)) nearest = i;
      const double gap = glm::length(glm::dvec3(pts[nearest]) - it->scan);
      clickLandmark(w, row, glm::dvec3(pts[nearest]));
      QVERIFY2(w.placed(name).has_value(), name.c_str());
      if (glm::length(*w.placed(name) - it->scan) >= gap + 4.0) {
        // Hidden from the front (the nostrils under the nose): look from below and click again.
        w.scanView()->orbitBy(0, -40, 1.0);
        clickLandmark(w, row, glm::dvec3(pts[nearest]));
        w.scanView()->orbitBy(0, 40, 1.0);
      }
      QVERIFY2(glm::length(*w.placed(name) - it->scan) < gap + 4.0, name.c_str());  // the point under the click
    }
    QCOMPARE(w.placedCount(), int(w.landmarkNames().size()));
    shoot(w, "scanfit-synthetic-placed.png");
    QTest::mouseClick(w.fitButton(), Qt::LeftButton);
    QVERIFY(w.fitReport().has_value());
    std::printf("synthetic, clicked: face mean %.3f median %.3f p95 %.3f mm\n", w.fitReport()->distance.mean,
                w.fitReport()->distance.median, w.fitReport()->distance.p95);
    QVERIFY(w.fitReport()->distance.mean <= kSyntheticMeanMm);
    QVERIFY(!w.landmarkTable()->item(0, 2)->text().isEmpty());  // each landmark's error listed
    shoot(w, "scanfit-synthetic-fitted.png");
    // Undo the fit, then the last pick (Ctrl+Z, the Edit menu's shortcut); redo both.
    // The fit's progress dialog had the focus: asked again until the window has it back (under a
    // loaded machine one 5-s wait was not always enough; a CI rehearsal failed here once).
    bool active = false;
    for (int tries = 0; tries < 6 && !active; ++tries) {
      w.activateWindow();
      active = QTest::qWaitForWindowActive(&w, 5000);
    }
    QVERIFY(active);
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(!w.fitReport().has_value());
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(w.placedCount(), int(w.landmarkNames().size()) - 1);
    QVERIFY(w.redo());
    QVERIFY(w.redo());
    QVERIFY(w.fitReport().has_value());
    const fs::path head = tmp_ / "head";
    QVERIFY(w.saveHead(head));
    QVERIFY(!mesh::readHeadModel(head).problem());
    const auto check = test::runCommand(std::string("'") + THEAD_CLI + "' model check '" + head.string() + "'");
    QCOMPARE(check.status, 0);
    // Reopened as the head to fit: the fitter takes it like the generic one.
    app::ScanFitWindow again;
    again.openHead(head);
    again.openScan(scanFile_);
    QVERIFY(again.acceptProposals());
    QVERIFY(again.fit());
  }

  void proposalsAcceptedAndFitted() {
    app::ScanFitWindow w;
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.openScan(scanFile_);
    QVERIFY(w.proposals().has_value());
    shoot(w, "scanfit-" + which_ + "-proposals.png");
    QTest::mouseClick(w.acceptButton(), Qt::LeftButton);
    QCOMPARE(w.placedCount(), int(w.landmarkNames().size()));
    QTest::mouseClick(w.fitButton(), Qt::LeftButton);
    QVERIFY(w.fitReport().has_value());
    std::printf("%s from the proposals: face mean %.3f median %.3f mm over %zu points\n", which_.c_str(),
                w.fitReport()->distance.mean, w.fitReport()->distance.median, w.fitReport()->distance.points);
    QVERIFY(w.fitReport()->distance.mean <= (which_ == "cyberware" ? kCyberwareMeanMm : kSyntheticMeanMm));
    shoot(w, "scanfit-" + which_ + "-fitted.png");
    w.styleBox()->setCurrentIndex(1);
    shoot(w, "scanfit-" + which_ + "-wireframe.png");
    // Turning one view turns the other.
    const QImage before = w.modelView()->grab().toImage();
    QTest::mousePress(w.scanView(), Qt::LeftButton, {}, {100, 200});
    QTest::mouseMove(w.scanView(), {160, 200});
    QTest::mouseMove(w.scanView(), {220, 205});
    QTest::mouseRelease(w.scanView(), Qt::LeftButton, {}, {220, 205});
    QVERIFY(w.modelView()->grab().toImage() != before);
  }

  void aBadFileIsAMessageAndTheWindowGoesOn() {
    app::ScanFitWindow w;
    w.show();
    test::writeBytes(tmp_ / "bad.ply",
                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n2\n3\n");
    QString message;
    const bool opened = widgets::guarded(
        &w, "test", [&] { w.openScan(tmp_ / "bad.ply"); }, &message);
    QVERIFY(!opened);
    QVERIFY2(message.contains("bad.ply") && message.contains("no x, y and z"), qPrintable(message));
    QVERIFY(!w.hasScan());
    QVERIFY(!w.fit());
    w.openScan(scanFile_);  // and then a good one opens
    QVERIFY(w.hasScan());
  }
};

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  const std::string which = argc > 1 ? argv[1] : "synthetic";
  ScanFitTest t(which);
  return QTest::qExec(&t, 1, argv);
}

#include "ScanFitTest.moc"
