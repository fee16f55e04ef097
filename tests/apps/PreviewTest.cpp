// The synthesis preview driven as a technician would: on the virtual talent's model (always) and
// on the GRID s1 model (when ../shared/data is there): open, type, Ctrl+Enter, play a second,
// pause, scrub, step, click a segment of the path; bad markup and a missing model told. Run as
// `preview_tests talent` or `preview_tests grid`; screenshots go to build/screenshots.
#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QPlainTextEdit>
#include <QProgressDialog>
#include <QSlider>
#include <QTableWidget>
#include <QTest>
#include <cmath>
#include <cstdio>

#include "AppFixtures.h"
#include "PreviewWindow.h"
#include "thead/database/ModelDatabase.h"
#include "thead/synthesis/SearchSettings.h"
#include "thead/widgets/CurvePlotView.h"
#include "thead/widgets/FrameStrip.h"
#include "thead/widgets/FrameView.h"

using namespace thead;
namespace fs = std::filesystem;

namespace {

/// Presses Cancel on every progress dialog as it shows (counted).
class CancelOnShow : public QObject {
 public:
  int cancelled = 0;
  bool eventFilter(QObject* o, QEvent* e) override {
    if (e->type() == QEvent::Show)
      if (auto* d = qobject_cast<QProgressDialog*>(o)) {
        d->cancel();
        ++cancelled;
      }
    return false;
  }
};

constexpr int kFramesOfAudio = 1;  // the video's frames against the sound's length x fps
constexpr int kWaitMs =
    30000;  // the longest a test waits for work the window does in the background (a loaded CI machine)

class PreviewTest : public QObject {
  Q_OBJECT
 public:
  explicit PreviewTest(std::string which) : which_(std::move(which)) {}

 private:
  std::string which_;
  fs::path model_;

  void shoot(QWidget& w, const std::string& name) {
    QTest::qWait(50);  // what follows the cursor once the picture is shown (the strip)
    const fs::path p = test::screenshotDir() / name;
    QVERIFY(w.grab().toImage().save(QString::fromStdString(p.string())));
    std::printf("screenshot: %s\n", p.c_str());
  }

  QString sentence() const {
    return which_ == "grid" ? "bin blue at f two now" : "Bob bought a big blue bag, \\!si=300 then Peter paid.";
  }

 private slots:
  void initTestCase() {
    qputenv("THEAD_NO_DIALOGS", "1");
    qputenv("THEAD_NO_AUDIO", "1");  // the timer is the clock: no sound device under xvfb
    const fs::path fixture = which_ == "grid" ? test::gridAppFixture() : test::talentAppFixture();
    if (fixture.empty()) QSKIP("real data ../shared/data/grid/s1 is absent");
    model_ = fixture / "m";
  }

  void typeSynthesizeAndLook() {
    app::PreviewWindow w;
    w.openModel(model_);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.textBox()->setFocus();
    QTest::keyClicks(w.textBox(), sentence());
    QVERIFY2(w.markupProblem().isEmpty(), qPrintable(w.markupProblem()));
    QTest::keyClick(w.textBox(), Qt::Key_Return, Qt::ControlModifier);
    QVERIFY2(w.result() != nullptr, qPrintable(w.lastMessage()));
    const core::PreviewResult& r = *w.result();
    std::printf("%s: %s; first frame %.3f s after Ctrl+Enter\n", which_.c_str(), r.summary().c_str(),
                w.firstFrameSeconds());
    const double audioFrames = r.plan.audio.duration().count() * r.plan.fps;
    QVERIFY(std::abs(static_cast<double>(r.frames.size()) - audioFrames) <= kFramesOfAudio);
    QVERIFY(!r.segments.empty());
    QCOMPARE(w.pathTable()->rowCount(), static_cast<int>(r.segments.size()));
    QCOMPARE(w.curveView()->curves().size(), size_t(3));
    QCOMPARE(w.currentFrame(), 0);
    QVERIFY(!w.frameView()->image().isNull());
    // Every frame belongs to a segment, and segments follow each other.
    for (size_t i = 0; i < r.frames.size(); ++i) QVERIFY(r.frames[i].segment >= 0);
    for (size_t s = 1; s < r.segments.size(); ++s) QCOMPARE(r.segments[s].firstFrame, r.segments[s - 1].lastFrame + 1);
    // Play a second, pause: the cursor moved on by about a second's frames and stays.
    w.play();
    QVERIFY(w.playing());
    QTest::qWait(1000);
    w.pause();
    const int after = w.currentFrame();
    std::printf("after a second of playback: frame %d (%.0f fps), %d dropped\n", after, r.plan.fps, w.droppedFrames());
    QVERIFY(after > 0);
    QTest::qWait(200);
    QCOMPARE(w.currentFrame(), after);
    // Scrub, step with the arrows, click a segment.
    auto* slider = w.findChild<QSlider*>("scrub");
    QVERIFY(slider);
    slider->setValue(10);
    QCOMPARE(w.currentFrame(), 10);
    w.frameView()->setFocus();
    QTest::keyClick(&w, Qt::Key_Right);
    QCOMPARE(w.currentFrame(), 11);
    QTest::keyClick(&w, Qt::Key_Left);
    QTest::keyClick(&w, Qt::Key_Left);
    QCOMPARE(w.currentFrame(), 9);
    const int row = static_cast<int>(r.segments.size()) / 2;
    emit w.pathTable()->cellClicked(row, 0);
    QCOMPARE(w.currentFrame(), r.segments[row].firstFrame);
    QCOMPARE(w.pathTable()->currentRow(), row);
    QVERIFY(!w.sourceView()->image().isNull());  // the recorded frame the segment came from
    // The strip: the chosen mouth samples around the cursor, the current one marked; a click moves.
    QTRY_COMPARE_WITH_TIMEOUT(w.mouthStrip()->frames().size(), size_t(9), kWaitMs);
    QTRY_VERIFY_WITH_TIMEOUT(w.mouthStrip()->frames()[4].caption.startsWith(QString::number(w.currentFrame()) + " "),
                             kWaitMs);
    QVERIFY(w.mouthStrip()->frames()[4].marked);
    QVERIFY(!w.mouthStrip()->frames()[4].image.isNull());
    const int before = w.currentFrame();
    QTest::mouseClick(w.mouthStrip(), Qt::LeftButton, {}, w.mouthStrip()->frameRect(6).center());
    QCOMPARE(w.currentFrame(), before + 2);
    QTRY_VERIFY_WITH_TIMEOUT(w.mouthStrip()->frames()[4].caption.startsWith(QString::number(before + 2) + " "),
                             kWaitMs);
    // Space plays to the end of a short stretch and stops there.
    w.showFrame(static_cast<int>(r.frames.size()) - 5);
    QTest::keyClick(&w, Qt::Key_Space);
    QVERIFY(w.playing());
    QTRY_VERIFY_WITH_TIMEOUT(!w.playing(), kWaitMs);
    QCOMPARE(w.currentFrame(), static_cast<int>(r.frames.size()) - 1);
    // Shift+Space plays the segments selected in the path table, and stops at their end.
    if (r.segments.size() >= 3) {
      const int s0 = 1, s1 = 2;
      w.pathTable()->clearSelection();
      for (int s = s0; s <= s1; ++s)
        w.pathTable()->selectionModel()->select(w.pathTable()->model()->index(s, 0),
                                                QItemSelectionModel::Select | QItemSelectionModel::Rows);
      QTest::keyClick(&w, Qt::Key_Space, Qt::ShiftModifier);
      QVERIFY(w.playing());
      QCOMPARE(w.playRange(), std::make_pair(r.segments[s0].firstFrame, r.segments[s1].lastFrame));
      int lowest = w.currentFrame();
      while (w.playing()) {
        lowest = std::min(lowest, w.currentFrame());
        QTest::qWait(5);
      }
      QCOMPARE(lowest, r.segments[s0].firstFrame);
      QCOMPARE(w.currentFrame(), r.segments[s1].lastFrame);
      QCOMPARE(w.pathTable()->selectionModel()->selectedRows().size(), s1 - s0 + 1);  // the selection stays
      std::printf("played the selection: frames %d-%d\n", r.segments[s0].firstFrame, r.segments[s1].lastFrame);
      QCOMPARE(w.playRange().second, -1);  // then Space plays the sentence again
    }
    // Ten seconds of looped playback: the frames a late tick skipped (printed, not asserted).
    const int droppedBefore = w.droppedFrames();
    w.setLoop(true);
    w.play();
    QTest::qWait(10000);
    QVERIFY(w.playing());
    w.pause();
    w.setLoop(false);
    std::printf("10 s of looped playback at %.0f fps: %d frames dropped\n", r.plan.fps,
                w.droppedFrames() - droppedBefore);
    w.showFrame(static_cast<int>(r.frames.size()) / 3);
    shoot(w, "preview-" + which_ + ".png");
  }

  void tuneAndCompare() {
    test::TempDir dir;
    app::PreviewWindow w;
    w.openModel(model_);
    w.show();
    w.setText(sentence());
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));
    const core::PreviewResult a = *w.result();
    QVERIFY(w.keepAsA());
    // A very heavy skip weight: the search keeps to recorded runs, fewer and longer segments.
    auto* box = w.findChild<QDoubleSpinBox*>("setting_skip_weight");
    QVERIFY(box);
    box->setValue(2.0);
    QCOMPARE(w.settings().selection.skipBase, 2.0);
    QTRY_VERIFY_WITH_TIMEOUT(w.result()->segments.size() != a.segments.size(), kWaitMs);
    const core::PreviewResult b = *w.result();
    std::printf("skip weight %.3f: %zu segments; 2.0: %zu segments\n", core::SelectionOptions{}.skipBase,
                a.segments.size(), b.segments.size());
    QVERIFY(b.segments.size() < a.segments.size());
    QCOMPARE(w.pathTable()->rowCount(), static_cast<int>(b.segments.size()));
    // Flip: A on screen (its path, its settings), flip again: B.
    w.showFrame(5);
    QTest::keyClick(&w, Qt::Key_B);
    QVERIFY(w.showingA());
    QCOMPARE(w.result()->segments.size(), a.segments.size());
    QCOMPARE(w.pathTable()->rowCount(), static_cast<int>(a.segments.size()));
    QCOMPARE(box->value(), core::SelectionOptions{}.skipBase);
    QCOMPARE(w.currentFrame(), 5);
    shoot(w, "preview-" + which_ + "-a.png");
    QVERIFY(w.flipAB());
    QVERIFY(!w.showingA());
    QCOMPARE(w.result()->segments.size(), b.segments.size());
    // Saved settings are what `thead synth --settings` reads; Reset brings the defaults back.
    w.saveSettings(dir / "search.json");
    core::SearchSettings read;
    core::readSearchSettings(dir / "search.json", read);
    QCOMPARE(read.selection.skipBase, 2.0);
    w.resetSettings();
    QCOMPARE(w.settings().selection.skipBase, core::SelectionOptions{}.skipBase);
    QCOMPARE(box->value(), core::SelectionOptions{}.skipBase);
    w.loadSettings(dir / "search.json");
    QCOMPARE(box->value(), 2.0);
    test::writeBytes(dir / "bad.json", R"({"format": "thead-search-settings", "settings": {"alpha": -1}})");
    try {
      w.loadSettings(dir / "bad.json");
      QFAIL("no error");
    } catch (const core::DataError& e) {
      QVERIFY(std::string(e.what()).find("alpha") != std::string::npos);
    }
    QCOMPARE(w.settings().selection.skipBase, 2.0);  // nothing changed by the bad file
  }

  void exportTheSentence() {
    test::TempDir dir;
    app::PreviewWindow w;
    w.openModel(model_);
    w.show();
    w.setText(sentence());
    QVERIFY(!w.exportVideo(dir / "early.mp4"));  // nothing synthesized yet
    QVERIFY(w.lastMessage().contains("synthesize"));
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));
    QVERIFY2(w.exportVideo(dir / "s.mp4"), qPrintable(w.lastMessage()));
    QVERIFY2(w.exportScript(dir / "s.json"), qPrintable(w.lastMessage()));
    const std::string script = test::readBytes(dir / "s.json");
    QVERIFY(script.find("thead-animation-script") != std::string::npos);
    QVERIFY(script.find("\"frame\": " + std::to_string(w.result()->frames.size() - 1)) != std::string::npos);
    if (test::runCommand("command -v ffprobe").status != 0) QSKIP("no ffprobe");
    auto probe = [&](const std::string& what) {
      return std::stod(test::runCommand("ffprobe -v error -select_streams " + what +
                                        " -show_entries stream=duration -of csv=p=0 '" + (dir / "s.mp4").string() + "'")
                           .output);
    };
    const double video = probe("v:0"), audio = probe("a:0");
    const double frame = 1.0 / w.result()->plan.fps;
    std::printf("exported: video %.3f s, audio %.3f s, preview %zu frames\n", video, audio, w.result()->frames.size());
    QVERIFY(std::abs(video - audio) <= frame + 0.05);  // AAC pads up to a packet
    QVERIFY(std::abs(video - w.result()->frames.size() * frame) <= frame);
  }

  void againstARecording() {
    app::PreviewWindow w;
    w.openModel(model_);
    w.show();
    const std::string id = which_ == "grid" ? "bbaf2n" : "t002";
    QVERIFY2(w.compareWith(id), qPrintable(w.lastMessage()));
    const core::RecordingComparison& c = *w.comparison();
    std::printf("%s\n", c.summary().c_str());
    QVERIFY(!c.recorded.empty());
    QCOMPARE(c.recorded.size(), c.synthesized.size());
    for (size_t i = 0; i < c.synthesized.size(); ++i)
      QVERIFY(w.comparison()->evaluation.chosenIds[i] != c.recorded[i].mouth);  // never its own frames
    // The figures are thead evaluate's for that sentence.
    const auto ev = test::runCommand(std::string(THEAD_CLI) + " evaluate --model '" + model_.string() +
                                     "' --leave-one-out --sentence " + id);
    QVERIFY2(ev.status == 0, ev.output.c_str());
    char r[16];
    std::snprintf(r, sizeof r, "%.3f", c.evaluation.correlation);
    const size_t row = ev.output.find("\n" + id + " ");
    QVERIFY2(row != std::string::npos, ev.output.c_str());
    const std::string line = ev.output.substr(row + 1, ev.output.find('\n', row + 1) - row - 1);
    std::printf("evaluate: %s\n", line.c_str());
    QVERIFY2(line.find(r) != std::string::npos, line.c_str());
    // The recording's sound, from the session beside the model, plays with both pictures in step.
    std::printf("%s\n", c.soundNote.c_str());
    QVERIFY2(!c.sound.samples.empty(), c.soundNote.c_str());
    QVERIFY(w.playComparison());
    QVERIFY(w.comparisonPlaying());
    QTest::qWait(600);
    QVERIFY(w.comparedFrame() > 0);
    w.pauseComparison();
    const int stopped = w.comparedFrame();
    QTest::qWait(100);
    QCOMPARE(w.comparedFrame(), stopped);
    // The side-by-side MP4: twice the width, the sentence's length, with sound.
    test::TempDir tmp;
    const fs::path pair = tmp.path() / "pair.mp4";
    QVERIFY2(w.exportComparison(pair), qPrintable(w.lastMessage()));
    const auto probe = test::runCommand(
        "ffprobe -v error -show_entries stream=codec_type,width,duration -of csv=p=0 '" + pair.string() + "'");
    std::printf("side by side: %s", probe.output.c_str());
    const int width = core::ModelDatabase::open(model_).camera().width;
    QVERIFY2(probe.output.find("video," + std::to_string(2 * (width / 2 * 2))) != std::string::npos,
             probe.output.c_str());
    QVERIFY(probe.output.find("audio") != std::string::npos);
    w.showComparedFrame(static_cast<int>(c.recorded.size()) / 2);
    QCOMPARE(w.comparedFrame(), static_cast<int>(c.recorded.size()) / 2);
    shoot(w, "preview-" + which_ + "-compare.png");
    QVERIFY(!w.compareWith("no-such-sentence"));
    QVERIFY(w.lastMessage().contains("no-such-sentence"));
  }

  /// Long work behind a progress bar: Cancel leaves what was on screen as it was.
  void cancelLongWork() {
    app::PreviewWindow w;
    w.openModel(model_);
    w.show();
    w.setText("Bob bought a big blue bag.");
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));
    const size_t frames = w.result()->frames.size();
    w.setProgressDelay(0);
    CancelOnShow cancel;
    qApp->installEventFilter(&cancel);
    QString paragraph;
    for (int i = 0; i < 40; ++i) paragraph += sentence() + " ";
    w.setText(paragraph);
    QVERIFY(!w.synthesize());
    std::printf("cancelled synthesis: %s (%d dialogs)\n", qPrintable(w.lastMessage()), cancel.cancelled);
    QVERIFY(cancel.cancelled >= 1);
    QVERIFY2(w.lastMessage().contains("cancelled"), qPrintable(w.lastMessage()));
    QCOMPARE(w.result()->frames.size(), frames);  // the last sentence stays on screen
    QVERIFY(!w.busy());
    // Opening: cancelled between its stages (a small model may be read before the click lands).
    const bool opened = w.openModel(model_);
    std::printf("opening with Cancel pressed: %s\n", opened ? "done before the cancel" : qPrintable(w.lastMessage()));
    if (!opened) QCOMPARE(w.result()->frames.size(), frames);  // nothing changed
    qApp->removeEventFilter(&cancel);
    QVERIFY(!w.busy());
    w.setProgressDelay(300);
    w.setText("Bob bought a big blue bag.");
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));  // and the window works on
  }

  /// The closure corrector discards frames while the preview has the model open: told, F5 reopens.
  void seesAnEditOfAnotherProgram() {
    test::TempDir tmp;
    const fs::path m = tmp.path() / "m";
    test::copyFolder(model_, m);
    app::PreviewWindow w;
    w.openModel(m);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    {
      core::ModelDatabase other = core::ModelDatabase::open(m);
      const std::string s = other.frames().front().sentence;
      other.discard(s, core::FrameRange{0, 4}, "a blink the technician did not want");
    }
    QTRY_VERIFY_WITH_TIMEOUT(w.lastMessage().contains("changed by another program"),
                             5 * app::PreviewWindow::kOutsideCheckMs);
    std::printf("%s: %s\n", which_.c_str(), qPrintable(w.lastMessage()));
    QAction* reopen = nullptr;
    for (QAction* a : w.findChildren<QAction*>())
      if (a->text() == "Re&open model") reopen = a;
    QVERIFY(reopen);
    QCOMPARE(reopen->shortcut(), QKeySequence(Qt::Key_F5));
    reopen->trigger();
    QVERIFY2(w.lastMessage().startsWith("model "), qPrintable(w.lastMessage()));
    QVERIFY(!w.checkOutsideChanges());
    w.setText(which_ == "grid" ? "bin blue" : "Bob bought a big blue bag.");
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));
  }

  /// The 3D renderer: the head model rendered with the chosen mouths.
  void threeDRenderer() {
    app::PreviewWindow w;
    w.openModel(model_);
    w.show();
    auto* box = w.findChild<QComboBox*>("renderer");
    QVERIFY(box);
    box->setCurrentIndex(box->findData("3d"));
    w.setText(which_ == "grid" ? "bin blue" : "Bob bought a big blue bag.");
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));
    w.showFrame(static_cast<int>(w.result()->frames.size()) / 2);
    const QImage img = w.frameView()->image();
    QVERIFY(!img.isNull());
    // Not a blank picture: the head is drawn.
    QImage grey = img.convertToFormat(QImage::Format_Grayscale8);
    int lo = 255, hi = 0;
    for (int y = 0; y < grey.height(); y += 4)
      for (int x = 0; x < grey.width(); x += 4)
        lo = std::min<int>(lo, qGray(grey.pixel(x, y))), hi = std::max<int>(hi, qGray(grey.pixel(x, y)));
    std::printf("3d renderer: %dx%d, grey %d..%d\n", img.width(), img.height(), lo, hi);
    QVERIFY(hi - lo > 60);
    shoot(w, "preview-" + which_ + "-3d.png");
  }

  void badInputIsAClearError() {
    app::PreviewWindow w;
    QVERIFY(!w.synthesize());
    QVERIFY2(w.lastMessage().contains("open a model"), qPrintable(w.lastMessage()));
    try {
      w.openModel(model_.parent_path() / "no-such-model");
      QFAIL("no error");
    } catch (const core::Error& e) {
      QVERIFY(std::string(e.what()).find("not a model folder") != std::string::npos);
    }
    w.openModel(model_);
    w.setText("Bob \\!si=abc bought");
    QVERIFY(!w.markupProblem().isEmpty());
    std::printf("bad markup: %s\n", qPrintable(w.markupProblem()));
    QVERIFY(!w.textBox()->extraSelections().isEmpty());
    QVERIFY(!w.synthesize());
    QVERIFY(w.lastMessage().contains("markup"));
    QVERIFY(w.result() == nullptr);
    w.setText("Bob bought");
    QVERIFY(w.markupProblem().isEmpty());
    QVERIFY(w.textBox()->extraSelections().isEmpty());
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));
    // Blinks off: the eyes stay open.
    auto* blinks = w.findChild<QCheckBox*>("blinks");
    QVERIFY(blinks);
    blinks->setChecked(false);
    w.setText(sentence() + " " + sentence());
    QVERIFY2(w.synthesize(), qPrintable(w.lastMessage()));
    for (const auto& e : w.result()->plan.blinks) QCOMPARE(e.openness, 1.0);
    blinks->setChecked(true);
    // Another model opened: nothing of the last one stays (no kept A to flip to, no result).
    QVERIFY(w.keepAsA());
    w.openModel(model_);
    QVERIFY(w.result() == nullptr);
    QVERIFY(!w.hasA());
    QVERIFY(!w.flipAB());
    QCOMPARE(w.pathTable()->rowCount(), 0);
  }
};

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  const std::string which = argc > 1 ? argv[1] : "talent";
  PreviewTest t(which);
  std::vector<char*> args = {argv[0]};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  return QTest::qExec(&t, static_cast<int>(args.size()), args.data());
}

#include "PreviewTest.moc"
