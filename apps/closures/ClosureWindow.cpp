#include "ClosureWindow.h"

#include <QAction>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QSplitter>
#include <QStatusBar>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelEdit.h"
#include "thead/widgets/CurvePlotView.h"
#include "thead/widgets/FrameStrip.h"
#include "thead/widgets/Messages.h"
#include "thead/widgets/ProgressDialog.h"
#include "thead/widgets/TimelineView.h"

namespace thead::app {

namespace fs = std::filesystem;
using core::Seconds;
using core::TimeRange;

namespace {

QImage bgrImage(const cv::Mat& m) {
  return m.empty() ? QImage() : widgets::imageFromBgr(m.data, m.cols, m.rows, m.step);
}
constexpr double kContextSeconds = 0.2;  // shown either side of the closure

QString range(TimeRange r) { return QString("%1-%2").arg(r.begin.count(), 0, 'f', 3).arg(r.end.count(), 0, 'f', 3); }
using core::keyOf;
}  // namespace

ClosureWindow::ClosureWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("thead closure corrector");
  buildUi();
  resize(1280, 860);
  connect(&outsideTimer_, &QTimer::timeout, this, [this] { guard([&] { checkOutsideChanges(); }); });
}

bool ClosureWindow::checkOutsideChanges() {
  if (!db_ || !db_->changedElsewhere()) return false;
  const int before = left();
  review();
  message(QString("the model was changed by another program: the closures are reviewed again (%1 left to check, "
                  "were %2)")
              .arg(left())
              .arg(before));
  return true;
}

void ClosureWindow::message(const QString& text, bool error) {
  lastMessage_ = text;
  widgets::tell(this, "thead closure corrector", text, error);
}

void ClosureWindow::buildUi() {
  auto* split = new QSplitter(this);
  // Left: filters, the list, the counter.
  auto* left = new QWidget(split);
  auto* lv = new QVBoxLayout(left);
  auto* filters = new QHBoxLayout;
  phonemeBox_ = new QComboBox(left);
  phonemeBox_->addItems({"all", "m", "b", "p"});
  sentenceBox_ = new QLineEdit(left);
  sentenceBox_->setPlaceholderText("sentence");
  hideClosedBox_ = new QCheckBox("hide closed", left);
  filters->addWidget(new QLabel("phoneme", left));
  filters->addWidget(phonemeBox_);
  filters->addWidget(sentenceBox_);
  filters->addWidget(hideClosedBox_);
  auto apply = [this] {
    const QString p = phonemeBox_->currentText();
    setFilter(p == "all" ? "" : p.toStdString(), sentenceBox_->text().trimmed().toStdString(),
              hideClosedBox_->isChecked());
  };
  connect(phonemeBox_, &QComboBox::currentIndexChanged, this, apply);
  connect(sentenceBox_, &QLineEdit::textChanged, this, apply);
  connect(hideClosedBox_, &QCheckBox::toggled, this, apply);
  table_ = new QTableWidget(0, 8, left);
  table_->setHorizontalHeaderLabels(
      {"sentence", "phone", "labelled (s)", "min gap (mm)", "confidence", "suggested (s)", "then", "status"});
  table_->horizontalHeader()->setSectionResizeMode(
      QHeaderView::Interactive);  // sized once per fill: per-cell sizing is quadratic
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  connect(table_, &QTableWidget::currentCellChanged, this, [this](int row, int, int, int) {
    if (row >= 0 && row < static_cast<int>(shown_.size())) {
      current_ = keyOf(shown_[row]);
      showSelected();
    }
  });
  counter_ = new QLabel(left);
  counter_->setObjectName("counter");
  lv->addLayout(filters);
  lv->addWidget(table_);
  lv->addWidget(counter_);

  // Right: the selected closure.
  auto* right = new QWidget(split);
  auto* rv = new QVBoxLayout(right);
  detail_ = new QLabel(right);
  detail_->setWordWrap(true);
  detail_->setMinimumHeight(3 * detail_->fontMetrics().height());
  detail_->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  strip_ = new widgets::FrameStrip(right);
  strip_->setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
  curve_ = new widgets::CurvePlotView(right);
  curve_->setMinimumHeight(200);
  timeline_ = new widgets::TimelineView(right);
  timeline_->setEditable(true);
  connect(timeline_, &widgets::TimelineView::boundaryDragged, this,
          [this](const QString&, double from, double to) { moveBoundary(Seconds(from), Seconds(to)); });
  auto* buttons = new QHBoxLayout;
  auto* accept = new QPushButton("&Accept suggestion", right);
  auto* reject = new QPushButton("&Reject (leave as is)", right);
  batchConfidence_ = new QDoubleSpinBox(right);
  batchConfidence_->setRange(0.1, 1.0);
  batchConfidence_->setSingleStep(0.05);
  batchConfidence_->setValue(0.9);
  auto* batch = new QPushButton("Accept all suggestions reaching", right);
  connect(accept, &QPushButton::clicked, this, [this] { acceptSuggestion(); });
  connect(reject, &QPushButton::clicked, this, [this] { toggleRejected(); });
  connect(batch, &QPushButton::clicked, this, [this] { acceptAllAbove(batchConfidence_->value()); });
  buttons->addWidget(accept);
  buttons->addWidget(reject);
  buttons->addStretch();
  buttons->addWidget(batch);
  buttons->addWidget(batchConfidence_);
  rv->addWidget(detail_);
  rv->addWidget(strip_);
  rv->addWidget(curve_, 1);
  rv->addWidget(timeline_);
  rv->addLayout(buttons);
  split->addWidget(left);
  split->addWidget(right);
  split->setStretchFactor(1, 2);
  split->setSizes({560, 720});
  setCentralWidget(split);

  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("&Open model...", QKeySequence::Open, this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Open a model folder");
    if (!d.isEmpty()) guard([&] { openModel(d.toStdString()); });
  });
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);
  QMenu* edit = menuBar()->addMenu("&Edit");
  edit->addAction("&Undo", QKeySequence::Undo, this, [this] { undo(); });
  edit->addAction("&Redo", QKeySequence::Redo, this, [this] { redo(); });
  edit->addSeparator();
  edit->addAction("Accept suggestion", QKeySequence(Qt::Key_A), this, [this] { acceptSuggestion(); });
  edit->addAction("Reject", QKeySequence(Qt::Key_R), this, [this] { toggleRejected(); });
  QMenu* go = menuBar()->addMenu("&Go");
  go->addAction("Next closure", QKeySequence(Qt::Key_Down), this, [this] { select(table_->currentRow() + 1); });
  go->addAction("Previous closure", QKeySequence(Qt::Key_Up), this, [this] { select(table_->currentRow() - 1); });
  statusBar();
}

void ClosureWindow::openModel(const fs::path& dir) {
  core::ModelDatabase db = core::ModelDatabase::open(dir);
  db_.emplace(std::move(db));
  rejected_ = core::readClosureRejections(dir);
  setWindowTitle(QString("thead closure corrector - %1").arg(QString::fromStdString(dir.filename().string())));
  current_.reset();
  review();
  select(0);
  outsideTimer_.start(kOutsideCheckMs);
}

void ClosureWindow::review(const std::string& sentence) {
  if (!db_) return;
  core::ClosureReviewOptions o = options_;
  o.sentence = sentence;
  std::vector<core::ClosureReview> fresh = core::reviewClosures(*db_, o);
  if (!sentence.empty()) {
    std::erase_if(all_, [&](const core::ClosureReview& r) { return r.sentence == sentence; });
    all_.insert(all_.end(), fresh.begin(), fresh.end());
    // Least confident first, unmeasured last (as reviewClosures orders them).
    std::stable_sort(all_.begin(), all_.end(), [](const core::ClosureReview& a, const core::ClosureReview& b) {
      if (a.measured() != b.measured()) return a.measured();
      return a.measured() && a.confidence < b.confidence;
    });
  } else {
    all_ = std::move(fresh);
  }
  refreshTable();
}

void ClosureWindow::setFilter(const std::string& phoneme, const std::string& sentence, bool hideClosed) {
  phonemeFilter_ = phoneme, sentenceFilter_ = sentence, hideClosed_ = hideClosed;
  refreshTable();
}

void ClosureWindow::refreshTable() {
  shown_.clear();
  for (const auto& r : all_) {
    if (!phonemeFilter_.empty() && std::string(core::phonemeName(r.phoneme)) != phonemeFilter_) continue;
    if (!sentenceFilter_.empty() && r.sentence.find(sentenceFilter_) == std::string::npos) continue;
    if (hideClosed_ && r.measured() && r.confidence >= 1) continue;
    shown_.push_back(r);
  }
  QSignalBlocker block(table_);
  table_->setUpdatesEnabled(false);
  table_->setRowCount(static_cast<int>(shown_.size()));
  int currentRow = -1;
  for (int i = 0; i < static_cast<int>(shown_.size()); ++i) {
    const auto& r = shown_[i];
    auto cell = [&](int c, const QString& s) { table_->setItem(i, c, new QTableWidgetItem(s)); };
    cell(0, QString::fromStdString(r.sentence));
    cell(1, QString::fromStdString(std::string(core::phonemeName(r.phoneme))));
    cell(2, range(r.labelled));
    cell(3, r.measured() ? QString::number(r.minOpeningMm, 'f', 2) : "-");
    cell(4, r.measured() ? QString::number(r.confidence, 'f', 2) : "not measured");
    cell(5, r.hasSuggestion() ? range(*r.suggested) : "");
    cell(6, r.hasSuggestion() ? QString::number(r.suggestedConfidence, 'f', 2) : "");
    const QString status = rejected(keyOf(r))  ? "rejected"
                           : !r.measured()     ? "?"
                           : r.confidence >= 1 ? "closed"
                                               : "to check";
    cell(7, status);
    if (r.measured() && r.confidence < 1 && !rejected(keyOf(r)))
      for (int c = 0; c < 8; ++c)  // the less confident, the warmer
        table_->item(i, c)->setBackground(QColor(255, 245 - static_cast<int>(45 * (1 - r.confidence)),
                                                 225 - static_cast<int>(40 * (1 - r.confidence))));
    if (current_ && keyOf(r) == *current_) currentRow = i;
  }
  if (table_->columnWidth(0) <= table_->horizontalHeader()->defaultSectionSize()) table_->resizeColumnsToContents();
  table_->setUpdatesEnabled(true);
  if (currentRow >= 0) table_->selectRow(currentRow);
  int measured = 0;
  for (const auto& r : all_) measured += r.measured();
  counter_->setText(QString("%1 closures left to check, of %2 (%3 measured, %4 rejected)")
                        .arg(left())
                        .arg(all_.size())
                        .arg(measured)
                        .arg(rejected_.size()));
  showSelected();
}

int ClosureWindow::left() const {
  int n = 0;
  for (const auto& r : all_) n += r.measured() && r.confidence < 1 && !rejected(keyOf(r));
  return n;
}

bool ClosureWindow::select(int row) {
  if (row < 0 || row >= static_cast<int>(shown_.size())) return false;
  current_ = keyOf(shown_[row]);
  QSignalBlocker block(table_);
  table_->selectRow(row);
  table_->setCurrentCell(row, 0);
  showSelected();
  return true;
}

std::optional<core::ClosureReview> ClosureWindow::selected() const {
  if (!current_) return std::nullopt;
  for (const auto& r : all_)
    if (keyOf(r) == *current_) return r;
  return std::nullopt;
}

void ClosureWindow::showSelected() {
  const auto r = selected();
  if (!r || !db_) {
    detail_->setText(db_ ? "No closure selected." : "Open a model (File > Open).");
    strip_->setFrames({});
    curve_->setCurves({});
    return;
  }
  window_ = {r->labelled.begin - Seconds(kContextSeconds), r->labelled.end + Seconds(kContextSeconds)};
  const auto segs = db_->segments(r->sentence);
  const auto frames = db_->frames(r->sentence);
  // The mouth samples of the frames in the window; those inside the labelled segment marked.
  std::vector<widgets::StripFrame> strip;
  widgets::Curve opening{"inner lip gap (mm)", QColor(200, 40, 40), {}, {}};
  for (const auto& f : frames) {
    const double gap = std::isfinite(f.openingMm) ? f.openingMm : std::numeric_limits<double>::quiet_NaN();
    opening.times.push_back(f.time);
    opening.values.push_back(f.discarded ? std::numeric_limits<double>::quiet_NaN() : gap);
    if (f.time < window_.begin.count() || f.time > window_.end.count()) continue;
    widgets::StripFrame s;
    if (auto m = db_->sample("mouth", f.id)) s.image = bgrImage(*m);
    s.caption = QString("%1 %2")
                    .arg(f.time, 0, 'f', 2)
                    .arg(std::isfinite(f.openingMm) ? QString::number(f.openingMm, 'f', 1) : "-");
    s.marked = r->labelled.contains(Seconds(f.time));
    strip.push_back(std::move(s));
  }
  strip_->setFrames(std::move(strip));
  curve_->setCurves({opening});
  double top = options_.openMm + 1;
  for (size_t i = 0; i < opening.times.size(); ++i)
    if (opening.times[i] >= window_.begin.count() && opening.times[i] <= window_.end.count() &&
        std::isfinite(opening.values[i]))
      top = std::max(top, opening.values[i] + 0.5);
  curve_->setValueRange(-0.5, top);
  curve_->setReferenceLine(options_.closedMm);
  core::Tier phones = core::Tier::intervalTier("phones");
  for (const auto& [name, range] : segs) phones.intervals.push_back({range, name});
  curve_->setPhones(phones);
  std::vector<std::pair<TimeRange, QColor>> hl = {{r->labelled, QColor(230, 60, 60, 50)}};
  if (r->hasSuggestion()) hl.push_back({*r->suggested, QColor(40, 180, 60, 60)});
  curve_->setHighlights(hl);
  curve_->setVisibleRange(window_);
  core::LabelTimeline tl;
  tl.tiers = {phones};
  tl.coverAllTiers();
  timeline_->setTimeline(tl);
  timeline_->setVisibleRange(window_);
  timeline_->setSnap(Seconds(0.001));
  QString d = QString("%1, segment %2: %3 labelled %4 s; smallest gap %5 mm, confidence %6.")
                  .arg(QString::fromStdString(r->sentence))
                  .arg(r->index)
                  .arg(QString::fromStdString(std::string(core::phonemeName(r->phoneme))))
                  .arg(range(r->labelled))
                  .arg(r->measured() ? QString::number(r->minOpeningMm, 'f', 2) : "-")
                  .arg(r->measured() ? QString::number(r->confidence, 'f', 2) : "not measured");
  if (r->hasSuggestion())
    d += QString(" Suggested: %1 s (confidence %2) -- the frames where the lips are closed (green).")
             .arg(range(*r->suggested))
             .arg(r->suggestedConfidence, 0, 'f', 2);
  if (rejected(*current_)) d += " Rejected: left as labelled.";
  detail_->setText(d);
}

bool ClosureWindow::acceptSuggestion() {
  const auto r = selected();
  if (!r || !r->hasSuggestion()) {
    message("this closure has no suggestion");
    return false;
  }
  return guard([&] {
    const auto moves = core::correctionMoves(*db_, *r);
    if (moves.empty()) throw core::DataError("the suggestion cannot be applied");
    const std::string d =
        r->sentence + ": " + std::string(core::phonemeName(r->phoneme)) + " moved onto the closed frames";
    const core::EditResult e = db_->moveBoundaries(moves, d);
    review(r->sentence);
    message(QString::fromStdString(d) + QString(" (%1 frames relabelled; Ctrl+Z undoes)").arg(e.framesChanged));
  });
}

void ClosureWindow::toggleRejected() {
  if (!current_) return;
  if (!rejected_.erase(*current_)) rejected_.insert(*current_);
  guard([&] { saveRejections(); });
  refreshTable();
}

void ClosureWindow::saveRejections() const { core::writeClosureRejections(db_->dir(), rejected_); }

int ClosureWindow::acceptAllAbove(double confidence) {
  if (!db_) return 0;
  int n = 0;
  guard([&] {
    const core::ClosureCorrectionResult c = core::applyClosureSuggestions(
        *db_, all_, confidence, [&](const core::ClosureReview& r) { return rejected(keyOf(r)); });
    if (!c.edit) {
      message(QString("no suggestion reaches confidence %1").arg(confidence, 0, 'f', 2));
      return;
    }
    n = c.closures;
    review();
    message(QString::fromStdString(c.description) + " -- one edit, Ctrl+Z undoes it");
  });
  return n;
}

bool ClosureWindow::moveBoundary(Seconds from, Seconds to) {
  const auto r = selected();
  if (!r) return false;
  return guard([&] {
    const auto segs = db_->segments(r->sentence);
    for (size_t i = 0; i + 1 < segs.size(); ++i)
      if (std::abs((segs[i].second.end - from).count()) <= core::kBoundaryTolerance.count()) {
        const core::EditResult e = db_->moveBoundary(r->sentence, static_cast<int>(i), to);
        review(r->sentence);
        message(QString::fromStdString(e.description));
        return;
      }
    throw core::DataError("no boundary between two segments there");
  });
}

bool ClosureWindow::undo() { return step(true); }
bool ClosureWindow::redo() { return step(false); }

bool ClosureWindow::step(bool back) {
  if (!db_) return false;
  std::optional<core::EditResult> e;
  if (!guard([&] { e = back ? db_->undo() : db_->redo(); })) return false;
  if (!e) {
    message(back ? "nothing to undo" : "nothing to redo");
    return false;
  }
  review();
  message(QString::fromStdString((back ? "undone: " : "redone: ") + e->description));
  return true;
}

}  // namespace thead::app
