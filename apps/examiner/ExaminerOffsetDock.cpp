// The examiner's A/V offset dock (thesis §2.5): the plosives of the sentence and the offsets set from them.
#include <QAction>
#include <QAudioFormat>
#include <QAudioSink>
#include <QBuffer>
#include <QCloseEvent>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QListWidget>
#include <QMediaDevices>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QStatusBar>
#include <QTableWidget>
#include <QToolBar>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ExaminerWindow.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelEdit.h"
#include "thead/labels/LabelFormat.h"
#include "thead/widgets/CurvePlotView.h"
#include "thead/widgets/FrameView.h"
#include "thead/widgets/Messages.h"
#include "thead/widgets/ProgressDialog.h"
#include "thead/widgets/TimeCursor.h"
#include "thead/widgets/TimelineView.h"
#include "thead/widgets/WaveformView.h"

namespace thead::app {

namespace fs = std::filesystem;
using core::Seconds;
using core::TimeRange;

void ExaminerWindow::buildOffsetDock() {
  auto* pd = new QDockWidget("A/V offset (plosives)", this);
  pd->setObjectName("plosivesDock");
  auto* pw = new QWidget(pd);
  auto* pv = new QVBoxLayout(pw);
  plosiveTable_ = new QTableWidget(0, 6, pw);
  plosiveTable_->setHorizontalHeaderLabels(
      {"phone", "labelled end (s)", "burst (s)", "lips part (s)", "offset (ms)", "residual (ms)"});
  plosiveTable_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  plosiveTable_->setSelectionBehavior(QAbstractItemView::SelectRows);
  plosiveTable_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  connect(plosiveTable_, &QTableWidget::cellClicked, this, [this](int row, int) {
    if (row < 0 || row >= static_cast<int>(plosives_.plosives.size())) return;
    const auto& p = plosives_.plosives[row];
    setTime(p.burst ? *p.burst : p.labelled.end);
  });
  plosiveSummary_ = new QLabel(pw);
  plosiveSummary_->setObjectName("plosiveSummary");
  plosiveSummary_->setWordWrap(true);
  offsetMs_ = new QDoubleSpinBox(pw);
  offsetMs_->setRange(-1000, 1000);
  offsetMs_->setDecimals(1);
  offsetMs_->setSuffix(" ms");
  auto* setOwn = new QPushButton("Set for this sentence", pw);
  auto* useMedian = new QPushButton("Use its median", pw);
  auto* clearOwn = new QPushButton("Use the session's", pw);
  auto* fromAll = new QPushButton("Session offset from all sentences...", pw);
  connect(setOwn, &QPushButton::clicked, this, [this] { setSentenceOffset(Seconds(offsetMs_->value() / 1000)); });
  connect(useMedian, &QPushButton::clicked, this, [this] {
    if (plosives_.medianOffset)
      setSentenceOffset(plosives_.medianOffset);
    else
      message("no plosive measured in this sentence", true);
  });
  connect(clearOwn, &QPushButton::clicked, this, [this] { setSentenceOffset(std::nullopt); });
  connect(fromAll, &QPushButton::clicked, this, [this] { setSessionOffsetFromAll(); });
  auto* row1 = new QHBoxLayout;
  row1->addWidget(new QLabel("offset (video late):", pw));
  row1->addWidget(offsetMs_);
  row1->addWidget(setOwn);
  auto* row2 = new QHBoxLayout;
  row2->addWidget(useMedian);
  row2->addWidget(clearOwn);
  row2->addWidget(fromAll);
  pv->addWidget(plosiveTable_);
  pv->addWidget(plosiveSummary_);
  pv->addLayout(row1);
  pv->addLayout(row2);
  pd->setWidget(pw);
  addDockWidget(Qt::RightDockWidgetArea, pd);
}

void ExaminerWindow::refreshPlosives() {
  plosives_ = {};
  if (track_) plosives_ = core::checkPlosives(audio_, labels(), *track_);
  plosiveTable_->setRowCount(static_cast<int>(plosives_.plosives.size()));
  const Seconds off = offset();
  for (int r = 0; r < static_cast<int>(plosives_.plosives.size()); ++r) {
    const auto& p = plosives_.plosives[r];
    auto cell = [&](int c, const QString& s) { plosiveTable_->setItem(r, c, new QTableWidgetItem(s)); };
    cell(0, QString::fromStdString(p.phone));
    cell(1, QString::number(p.labelled.end.count(), 'f', 3));
    cell(2, p.burst ? QString::number(p.burst->count(), 'f', 3) : "-");
    cell(3, p.lipsPart ? QString::number(p.lipsPart->count(), 'f', 3) : "-");
    cell(4, p.offset() ? ms(*p.offset()) : QString::fromStdString(p.problem));
    cell(5, p.offset() ? ms(*p.offset() - off) : "");
  }
  QString s;
  if (!track_)
    s = "No analysis of this sentence: run thead analyze SESSION to measure the lips.";
  else if (plosives_.medianOffset)
    s = QString("%1 of %2 plosives measured; median offset %3 ms (video late when positive).")
            .arg(plosives_.measured)
            .arg(plosives_.plosives.size())
            .arg(ms(*plosives_.medianOffset));
  else
    s = QString("%1 plosives, none measured.").arg(plosives_.plosives.size());
  if (session_ && current_ >= 0) {
    const core::Sentence* st = session_->find(item().id);
    s += QString(" In use: %1 ms (%2).").arg(ms(off)).arg(st && st->avOffset ? "this sentence's own" : "the session's");
  } else {
    s += " (Files opened alone: an offset cannot be saved.)";
  }
  plosiveSummary_->setText(s);
  QSignalBlocker b(offsetMs_);
  offsetMs_->setValue(1000 * off.count());
}

void ExaminerWindow::setSentenceOffset(std::optional<Seconds> off) {
  if (!session_ || current_ < 0) {
    message("open a session to save an offset", true);
    return;
  }
  guard([&] {
    core::Sentence& sentence = *session_->find(item().id);
    const std::optional<Seconds> before = sentence.avOffset;
    sentence.avOffset = off;
    try {
      session_->save();
    } catch (...) {
      sentence.avOffset = before;  // not saved: the sentence keeps the offset it had
      throw;
    }
    frame_ = -1;
    refreshCurves();
    refreshPlosives();
    showFrame();
    message(off ? QString("offset of %1 set to %2 ms (saved in the session)")
                      .arg(QString::fromStdString(item().id))
                      .arg(ms(*off))
                : QString("%1 uses the session's offset").arg(QString::fromStdString(item().id)));
  });
}

std::optional<Seconds> ExaminerWindow::setSessionOffsetFromAll() {
  if (!session_) {
    message("open a session to save an offset", true);
    return std::nullopt;
  }
  core::SessionPlosiveReport r;
  bool ok = guard([&] {
    widgets::runWithProgress(this, "Measuring the plosives of every sentence",
                             [&](core::ProgressSink& p) { r = core::checkSessionPlosives(*session_, {}, p); });
  });
  if (!ok || r.cancelled) return std::nullopt;
  // Sentences that could not be checked (no labels, no analysis) do not count; say how many.
  const QString left = r.failures.empty() ? QString()
                                          : QString("; %1 sentence(s) not measured, e.g. %2: %3")
                                                .arg(r.failures.size())
                                                .arg(QString::fromStdString(r.failures.front().id))
                                                .arg(QString::fromStdString(r.failures.front().message));
  if (!r.median()) {
    message("no plosive measured in the session" + left, true);
    return std::nullopt;
  }
  const Seconds median = *r.median();
  const Seconds before = session_->avOffset();
  ok = guard([&] {
    session_->setAvOffset(median);
    try {
      session_->save();
    } catch (...) {
      session_->setAvOffset(before);  // not saved: the session keeps the offset it had
      throw;
    }
  });
  if (!ok) return std::nullopt;
  frame_ = -1;
  refreshCurves();
  refreshPlosives();
  showFrame();
  message(QString("session offset set to %1 ms, the median of %2 plosives (saved)%3")
              .arg(ms(median))
              .arg(r.offsets.size())
              .arg(left));
  return median;
}

}  // namespace thead::app
