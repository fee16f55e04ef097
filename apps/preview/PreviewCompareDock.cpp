// The preview's "Against a recording" dock: a recorded sentence of the model synthesized with
// itself left out, beside the recording, with thead evaluate's figures.
#include <QCheckBox>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QScrollArea>
#include <QSlider>
#include <QSpinBox>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "PreviewFormat.h"
#include "PreviewWindow.h"
#include "thead/base/Error.h"
#include "thead/widgets/CurvePlotView.h"
#include "thead/widgets/FrameView.h"
#include "thead/widgets/ProgressDialog.h"

namespace thead::app {

void PreviewWindow::buildCompareDock() {
  auto* dock = new QDockWidget("Against a recording", this);
  dock->setObjectName("compare");
  auto* body = new QWidget;
  auto* v = new QVBoxLayout(body);
  auto* row = new QHBoxLayout;
  compareSentence_ = new QComboBox;
  compareSentence_->setObjectName("compareSentence");
  compareSentence_->setToolTip("a recorded sentence of the model: synthesized from its labels with itself left out");
  auto* go = new QPushButton("Compare");
  connect(go, &QPushButton::clicked, this, [this] { compareWith(compareSentence_->currentText().toStdString()); });
  row->addWidget(new QLabel("sentence"));
  row->addWidget(compareSentence_, 1);
  row->addWidget(go);
  v->addLayout(row);
  compareFigures_ = new QLabel("pick a recorded sentence and Compare");
  compareFigures_->setWordWrap(true);
  v->addWidget(compareFigures_);
  auto* pictures = new QHBoxLayout;
  recordedView_ = new widgets::FrameView;
  synthesizedView_ = new widgets::FrameView;
  recordedView_->setMinimumSize(200, 160);
  synthesizedView_->setMinimumSize(200, 160);
  auto* left = new QVBoxLayout;
  left->addWidget(new QLabel("recording"));
  left->addWidget(recordedView_, 1);
  auto* right = new QVBoxLayout;
  right->addWidget(new QLabel("synthesis (left out)"));
  right->addWidget(synthesizedView_, 1);
  pictures->addLayout(left);
  pictures->addLayout(right);
  v->addLayout(pictures, 1);
  auto* transport = new QHBoxLayout;
  comparePlay_ = new QPushButton("Play");
  comparePlay_->setToolTip("play both in step, with the recording's sound");
  comparePlay_->setEnabled(false);
  connect(comparePlay_, &QPushButton::clicked, this,
          [this] { comparisonPlaying() ? pauseComparison() : (void)playComparison(); });
  compareSlider_ = new QSlider(Qt::Horizontal);
  compareSlider_->setObjectName("compareScrub");
  compareSlider_->setEnabled(false);
  connect(compareSlider_, &QSlider::valueChanged, this, [this](int f) { showComparedFrame(f); });
  auto* save = new QPushButton("Export side by side...");
  save->setToolTip("the recording beside the synthesis as an MP4, with the recording's sound");
  connect(save, &QPushButton::clicked, this, [this] {
    if (!comparison_) return;
    const QString f = QFileDialog::getSaveFileName(
        this, "Export the comparison", QString::fromStdString(comparison_->evaluation.sentence + "-side-by-side.mp4"),
        "MP4 video (*.mp4)");
    if (!f.isEmpty()) exportComparison(f.toStdString());
  });
  transport->addWidget(comparePlay_);
  transport->addWidget(compareSlider_, 1);
  transport->addWidget(save);
  v->addLayout(transport);
  compareSound_ = new QLabel;
  compareSound_->setWordWrap(true);
  v->addWidget(compareSound_);
  compareCurve_ = new widgets::CurvePlotView;
  compareCurve_->setMinimumHeight(150);
  connect(compareCurve_, &widgets::CurvePlotView::timeClicked, this, [this](double s) {
    if (comparison_) showComparedFrame(static_cast<int>(std::floor(s * comparison_->fps)));
  });
  v->addWidget(compareCurve_);
  dock->setWidget(body);
  addDockWidget(Qt::RightDockWidgetArea, dock);
  dock->hide();  // View > Against a recording
}

bool PreviewWindow::compareWith(const std::string& sentence) {
  return guard([&] {
    if (!head_) throw core::DataError("open a model first");
    requireIdle();
    pauseComparison();
    core::RecordingComparison c = core::compareWithRecording(*head_, sentence, settings_.selection);
    if (c.recorded.empty()) throw core::DataError("the model keeps no frame of " + sentence);
    compareRenderer_ = core::makeHeadRenderer(*head_, core::HeadRendererKind::TwoAndHalfD);
    comparison_ = std::move(c);
    {
      const QSignalBlocker quiet(compareSentence_);
      compareSentence_->setCurrentText(QString::fromStdString(sentence));
    }
    const core::LeaveOneOutResult& e = comparison_->evaluation;
    std::vector<double> t;
    for (size_t i = 0; i < e.recorded.size(); ++i) t.push_back(i / comparison_->fps);
    compareCurve_->setCurves({{"recording, mm", QColor(40, 40, 40), t, e.recorded, 0},
                              {"synthesis, mm", QColor(200, 40, 40), t, e.synthesized, 0}});
    compareCurve_->setVisibleRange({core::Seconds(0.0), core::Seconds(t.size() / comparison_->fps)});
    compareFigures_->setText(
        QString("correlation %1, RMS %2 mm, closures %3 of %4 (where the recording closes: %5 of %6)")
            .arg(num(e.correlation, 3))
            .arg(num(e.rmsMm))
            .arg(e.closuresHit)
            .arg(e.closures)
            .arg(e.recordedClosuresHit)
            .arg(e.recordedClosures));
    compareSlider_->blockSignals(true);
    compareSlider_->setRange(0, static_cast<int>(comparison_->recorded.size()) - 1);
    compareSlider_->setEnabled(true);
    compareSlider_->blockSignals(false);
    comparePlay_->setEnabled(true);
    compareSound_->setText(QString::fromStdString(comparison_->soundNote));
    if (auto* dock = findChild<QDockWidget*>("compare")) dock->show();
    comparedFrame_ = -1;
    showComparedFrame(0);
    message(QString::fromStdString(comparison_->summary()));
  });
}

void PreviewWindow::showComparedFrame(int frame) {
  if (!comparison_) return;
  frame = std::clamp(frame, 0, static_cast<int>(comparison_->recorded.size()) - 1);
  if (frame == comparedFrame_) return;
  comparedFrame_ = frame;
  guard([&] {
    for (auto [f, view] : {std::pair{comparison_->recorded[frame], recordedView_},
                           std::pair{comparison_->synthesized[frame], synthesizedView_}}) {
      const cv::Mat bgr = compareRenderer_->render(f);
      view->setImage(widgets::imageFromBgr(bgr.data, bgr.cols, bgr.rows, bgr.step));
    }
  });
  const QSignalBlocker quiet(compareSlider_);
  compareSlider_->setValue(frame);
  compareCurve_->setCursor(core::Seconds(frame / comparison_->fps));
}

bool PreviewWindow::playComparison() {
  if (!comparison_ || comparisonPlaying()) return false;
  pause();
  const int n = static_cast<int>(comparison_->recorded.size());
  if (comparedFrame_ >= n - 1) showComparedFrame(0);
  startPlayback(comparedFrame_ / comparison_->fps, compareTimer_, comparison_->fps, comparison_->sound);
  comparePlay_->setText("Pause");
  return true;
}

void PreviewWindow::pauseComparison() {
  if (!compareTimer_.isActive()) return;
  compareTimer_.stop();
  stopAudio();
  comparePlay_->setText("Play");
}

void PreviewWindow::compareTick() {
  const int n = static_cast<int>(comparison_->recorded.size());
  const double t = clockSeconds();
  if (t >= n / comparison_->fps) {
    showComparedFrame(n - 1);
    pauseComparison();
    return;
  }
  showComparedFrame(core::frameAtTime(comparison_->fps, n, t));
}

bool PreviewWindow::exportComparison(const std::filesystem::path& out) {
  return guard([&] {
    if (!comparison_) throw core::DataError("compare with a recording first (View > Against a recording)");
    requireIdle();
    pauseComparison();
    core::ComparisonVideoReport report;
    const BusyScope busy(busy_);
    const widgets::ProgressOutcome done = widgets::runWithProgress(
        this, "Exporting the comparison",
        [&](core::ProgressSink& p) { report = core::writeComparisonVideo(*head_, *comparison_, out, p); });
    if (done.cancelled || report.cancelled) {
      message("export cancelled: nothing written");
      return;
    }
    message(QString("exported %1: %2 frames side by side at %3 fps, %4")
                .arg(QString::fromStdString(out.string()))
                .arg(report.frames)
                .arg(report.fps)
                .arg(report.withSound ? "with the recording's sound" : "without sound"));
  });
}

}  // namespace thead::app
