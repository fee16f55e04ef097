// The closure corrector driven as a technician would: on the virtual talent's model with one
// closure put off the closed lips on purpose (always), and on the GRID s1 model (when
// ../shared/data is there). Run as `closures_tests talent` or `closures_tests grid`;
// screenshots go to build/screenshots.
#include <QApplication>
#include <QTest>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "AppFixtures.h"
#include "ClosureWindow.h"
#include "thead/labels/LabelEdit.h"
#include "thead/widgets/FrameStrip.h"
#include "thead/widgets/TimelineView.h"

using namespace thead;
namespace fs = std::filesystem;

namespace {

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

constexpr double kPastS = 0.02;  // how far before its old start the talent's closure is pulled into the vowel before it

class ClosuresTest : public QObject {
  Q_OBJECT
 public:
  explicit ClosuresTest(std::string which) : which_(std::move(which)) {}

 private:
  std::string which_;
  test::TempDir dir_;
  fs::path model_;
  std::optional<app::ClosureKey> spoiled_;

  void shoot(QWidget& w, const std::string& name) {
    const fs::path p = test::screenshotDir() / name;
    QVERIFY(w.grab().toImage().save(QString::fromStdString(p.string())));
    std::printf("screenshot: %s\n", p.c_str());
  }

  int rowOf(const app::ClosureWindow& w, const app::ClosureKey& k) {
    for (int i = 0; i < static_cast<int>(w.shown().size()); ++i)
      if (w.shown()[i].sentence == k.sentence && w.shown()[i].index == k.index) return i;
    return -1;
  }

 private slots:
  void initTestCase() {
    qputenv("THEAD_NO_DIALOGS", "1");
    const fs::path fixture = which_ == "grid" ? test::gridAppFixture() : test::talentAppFixture();
    if (fixture.empty()) QSKIP("real data ../shared/data/grid/s1 is absent");
    model_ = dir_ / "m";
    test::copyFolder(fixture / "m", model_);
    if (which_ != "talent") return;
    // Put one m off the closed lips: moved earlier into the vowel before it, kPastS before its old start.
    core::ModelDatabase db = core::ModelDatabase::open(model_);
    for (const auto& s : db.sentences()) {
      const auto segs = db.segments(s.id);
      for (size_t i = 1; i + 1 < segs.size() && !spoiled_; ++i) {
        const core::Seconds shift = segs[i].second.duration() + core::Seconds(kPastS);
        const auto prev = core::phonemeFromName(segs[i - 1].first);
        if (segs[i].first != "m" || !prev || !core::isVowel(*prev) ||
            segs[i - 1].second.duration() < shift + core::Seconds(0.01))
          continue;
        db.moveBoundaries({{s.id, static_cast<int>(i - 1), segs[i].second.begin - shift},
                           {s.id, static_cast<int>(i), segs[i].second.end - shift}},
                          "test: a closure put off the lips");
        spoiled_ = app::ClosureKey{s.id, static_cast<int>(i)};
      }
    }
    QVERIFY2(spoiled_.has_value(), "the talent says an m after a long vowel");
  }

  void theCliLeavesARejectedClosureAsLabelled() {
    // A closure the technician rejects here stays as labelled when thead closures applies the
    // suggestions in a batch (both read MODEL/closure-review.json through core).
    std::optional<core::ClosureReview> pick;
    {
      app::ClosureWindow w;
      w.openModel(model_);
      w.show();
      w.activateWindow();
      QVERIFY(QTest::qWaitForWindowActive(&w));
      for (int i = 0; i < static_cast<int>(w.shown().size()) && !pick; ++i) {
        const core::ClosureReview& c = w.shown()[static_cast<size_t>(i)];
        if (c.hasSuggestion() && c.confidence < 0.9 && c.suggestedConfidence >= 0.9) w.select(i), pick = c;
      }
      if (!pick) QSKIP("no suggestion reaches 0.9 in this model");
      QTest::keyClick(&w, Qt::Key_R);
      QVERIFY(w.rejected(core::keyOf(*pick)));
    }
    // Whatever happens below, the closure is not left rejected for the tests after this one.
    struct Unreject {
      fs::path model;
      ~Unreject() { core::writeClosureRejections(model, {}); }
    } unreject{model_};
    const std::string model = " '" + model_.string() + "'";
    const auto r = test::runCommand(std::string(THEAD_CLI) + " closures" + model + " --apply-above 0.9");
    QVERIFY2(r.status == 0, r.output.c_str());
    std::printf("%s: %s", which_.c_str(), r.output.substr(r.output.find("1 closure rejected")).c_str());
    QVERIFY2(r.output.find("1 closure rejected in the closure corrector left as labelled") != std::string::npos,
             r.output.c_str());
    {
      core::ModelDatabase db = core::ModelDatabase::open(model_);
      const core::TimeRange now = db.segments(pick->sentence).at(static_cast<size_t>(pick->index)).second;
      QCOMPARE(now.begin.count(), pick->labelled.begin.count());
      QCOMPARE(now.end.count(), pick->labelled.end.count());
    }
    // The model as it was for the tests below: the batch undone, the closure no longer rejected.
    if (r.output.find("boundaries moved") != std::string::npos) {
      const auto u = test::runCommand(std::string(THEAD_CLI) + " db undo" + model);
      QVERIFY2(u.status == 0, u.output.c_str());
    }
    core::writeClosureRejections(model_, {});
    app::ClosureWindow w;
    w.openModel(model_);
    QVERIFY(!w.rejected(core::keyOf(*pick)));  // (and again when unreject goes)
  }

  void listsWorstFirstAndAcceptsASuggestionWithUndo() {
    app::ClosureWindow w;
    auto t0 = std::chrono::steady_clock::now();
    w.openModel(model_);
    const double openS = seconds(t0);
    w.show();
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    QVERIFY(!w.closures().empty());
    // Worst first.
    for (size_t i = 1; i < w.closures().size(); ++i)
      if (w.closures()[i].measured()) QVERIFY(w.closures()[i - 1].confidence <= w.closures()[i].confidence);
    int suggested = 0, measured = 0;
    for (const auto& c : w.closures()) suggested += c.hasSuggestion(), measured += c.measured();
    std::printf("%s: %zu closures, %d measured, %d to check, %d with a suggestion\n", which_.c_str(),
                w.closures().size(), measured, w.left(), suggested);
    QVERIFY(w.left() > 0);
    // The first closure with a suggestion (on the talent: the one put off the lips).
    int row = -1;
    for (int i = 0; i < static_cast<int>(w.shown().size()) && row < 0; ++i)
      if (w.shown()[i].hasSuggestion()) row = i;
    QVERIFY(row >= 0);
    if (spoiled_) QCOMPARE(w.shown()[row].sentence, spoiled_->sentence);
    t0 = std::chrono::steady_clock::now();
    QVERIFY(w.select(row));
    const double selectS = seconds(t0);
    const core::ClosureReview before = *w.selected();
    QVERIFY(!w.strip()->frames().empty());
    int marked = 0;
    for (const auto& f : w.strip()->frames()) {
      marked += f.marked;
      QVERIFY(!f.image.isNull());
    }
    QVERIFY(marked > 0 || before.labelled.duration().count() < 0.04);
    shoot(w, "closures-" + which_ + ".png");
    const int left = w.left();
    t0 = std::chrono::steady_clock::now();
    QTest::keyClick(&w, Qt::Key_A);  // accept
    const double acceptS = seconds(t0);
    const app::ClosureKey key{before.sentence, before.index};
    auto now = [&]() -> core::ClosureReview {
      for (const auto& c : w.closures())
        if (c.sentence == key.sentence && c.index == key.index) return c;
      return {};
    };
    QVERIFY(now().confidence > before.confidence);
    QCOMPARE(now().confidence, before.suggestedConfidence);
    QVERIFY(w.left() <= left);
    QVERIFY(!w.database().history().empty());
    // Undo (Ctrl+Z) puts it back; redo again.
    t0 = std::chrono::steady_clock::now();
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    std::printf("%s: open %.2f s, select %.3f s, accept %.3f s, undo %.3f s\n", which_.c_str(), openS, selectS, acceptS,
                seconds(t0));
    QCOMPARE(now().confidence, before.confidence);
    QCOMPARE(now().labelled, before.labelled);
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QCOMPARE(now().confidence, before.suggestedConfidence);
  }

  void dragsABoundaryFiltersRejectsAndBatchAccepts() {
    app::ClosureWindow w;
    w.openModel(model_);
    w.show();
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    // Filter by phoneme: only that phoneme shows.
    w.setFilter("m", "", false);
    for (const auto& c : w.shown()) QCOMPARE(std::string(core::phonemeName(c.phoneme)), std::string("m"));
    // ... by sentence: only those whose id holds the text.
    const std::string some = w.closures().front().sentence;
    w.setFilter("", some, false);
    QVERIFY(!w.shown().empty());
    for (const auto& c : w.shown()) QVERIFY(c.sentence.find(some) != std::string::npos);
    // ... and closed ones hidden.
    w.setFilter("", "", true);
    for (const auto& c : w.shown()) QVERIFY(!(c.measured() && c.confidence >= 1));
    w.setFilter("", "", false);
    QVERIFY(w.select(0));
    const core::ClosureReview r = *w.selected();
    // Drag the closure's end boundary 10 ms later with the mouse.
    widgets::TimelineView* tv = w.timelineView();
    const double pxPerS = tv->width() / tv->visibleRange().duration().count();
    const int x0 = static_cast<int>(std::lround(tv->xOf(r.labelled.end)));
    const int x1 = x0 + static_cast<int>(std::lround(0.010 * pxPerS));
    const size_t history = w.database().history().size();
    QTest::mousePress(tv, Qt::LeftButton, {}, QPoint(x0, 10));
    QTest::mouseMove(tv, QPoint(x1, 10));
    QTest::mouseRelease(tv, Qt::LeftButton, {}, QPoint(x1, 10));
    QCOMPARE(w.database().history().size(), history + 1);
    const auto segs = w.database().segments(r.sentence);
    QVERIFY(std::abs((segs[r.index].second.end - r.labelled.end).count() - 0.010) < 2.0 / pxPerS);
    QVERIFY(w.undo());
    QCOMPARE(w.database().segments(r.sentence)[r.index].second.end.count(), r.labelled.end.count());
    // Reject: the closure is no longer left to check, and stays rejected after reopening.
    const int left = w.left();
    if (r.measured() && r.confidence < 1) {
      QTest::keyClick(&w, Qt::Key_R);
      QCOMPARE(w.left(), left - 1);
      app::ClosureWindow again;
      again.openModel(model_);
      QVERIFY(again.rejected({r.sentence, r.index}));
      QTest::keyClick(&w, Qt::Key_R);  // and back
      QCOMPARE(w.left(), left);
    }
    // Batch accept: one history entry for all.
    int eligible = 0;
    for (const auto& c : w.closures())
      eligible += c.hasSuggestion() && c.confidence < 0.9 && c.suggestedConfidence >= 0.9;
    const size_t h2 = w.database().history().size();
    const int moved = w.acceptAllAbove(0.9);
    QCOMPARE(moved, eligible);
    std::printf("%s: %d suggestions reach 0.9, accepted as one edit; %d closures left to check\n", which_.c_str(),
                moved, w.left());
    if (moved > 0) QCOMPARE(w.database().history().size(), h2 + 1);
  }

  void findsTheChangesAfterReopening() {
    // What the previous tests left: their accepted corrections are in the model on disk.
    std::vector<core::ClosureReview> was;
    {
      core::ModelDatabase db = core::ModelDatabase::open(model_);
      QVERIFY(!db.history().empty());
      was = core::reviewClosures(db);
    }
    app::ClosureWindow w;
    w.openModel(model_);
    QCOMPARE(w.closures().size(), was.size());
    for (size_t i = 0; i < was.size(); ++i) QCOMPARE(w.closures()[i].labelled, was[i].labelled);
    if (spoiled_) {
      // The spoiled closure is closed again.
      for (const auto& c : w.closures())
        if (c.sentence == spoiled_->sentence && c.index == spoiled_->index) QCOMPARE(c.confidence, 1.0);
    }
  }

  void seesTheEditsOfAnotherProgram() {
    // thead db (or a second corrector) moves a closure's end while this one has the model open.
    app::ClosureWindow w;
    w.openModel(model_);
    w.show();
    QVERIFY(!w.closures().empty());
    const core::ClosureReview c = w.closures().front();
    const core::TimeRange was = c.labelled;
    {
      core::ModelDatabase other = core::ModelDatabase::open(model_);
      other.moveBoundary(c.sentence, c.index, was.end - core::Seconds(0.01));
    }
    QTRY_VERIFY_WITH_TIMEOUT(w.lastMessage().contains("changed by another program"),
                             5 * app::ClosureWindow::kOutsideCheckMs);
    std::printf("%s: %s\n", which_.c_str(), w.lastMessage().toUtf8().constData());
    bool found = false;
    for (const auto& r : w.closures())
      if (r.sentence == c.sentence && r.index == c.index) {
        found = true;
        QVERIFY(std::abs((r.labelled.end - (was.end - core::Seconds(0.01))).count()) < 1e-6);
      }
    QVERIFY(found);
    // This window made no edit: its undo is the model's last (the other program's move).
    QVERIFY(w.undo());
    QVERIFY(w.lastMessage().contains("undone"));
    QVERIFY2(!w.checkOutsideChanges(), "its own undo is not another's change");
  }

  void badInputIsAClearError() {
    app::ClosureWindow w;
    try {
      w.openModel(dir_ / "no-such-model");
      QFAIL("no error");
    } catch (const core::Error& e) {
      std::printf("no model: %s\n", e.what());
    }
    test::writeBytes(model_ / "closure-review.json", "{not json");
    try {
      w.openModel(model_);
      QFAIL("no error");
    } catch (const core::DataError& e) {
      QVERIFY(std::string(e.what()).find("closure-review.json") != std::string::npos);
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  const std::string which = argc > 1 ? argv[1] : "talent";
  ClosuresTest t(which);
  std::vector<char*> args = {argv[0]};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  return QTest::qExec(&t, static_cast<int>(args.size()), args.data());
}

#include "ClosuresTest.moc"
