// The examiner's training dock: marked frames and colour samples of analysis-training.json.
#include <QAction>
#include <QApplication>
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
#include "FnCommand.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelEdit.h"
#include "thead/labels/LabelFormat.h"
#include "thead/model/GenericHead.h"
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

namespace {

const char* clickName(TrainingClick c) {
  switch (c) {
    case TrainingClick::SetPoint:
      return "set the selected point";
    case TrainingClick::SampleSkin:
      return "sample skin";
    case TrainingClick::SampleLips:
      return "sample lips";
    case TrainingClick::SampleHair:
      return "sample hair";
    default:
      return "move the cursor only";
  }
}

}  // namespace

void ExaminerWindow::buildTrainingDock() {
  auto* td = new QDockWidget("Analysis training", this);
  td->setObjectName("trainingDock");
  auto* tw = new QWidget(td);
  auto* tv = new QVBoxLayout(tw);
  trainingInfo_ = new QLabel(tw);
  trainingInfo_->setWordWrap(true);
  trainingPoints_ = new QListWidget(tw);
  clickCombo_ = new QComboBox(tw);
  for (auto c : {TrainingClick::None, TrainingClick::SetPoint, TrainingClick::SampleSkin, TrainingClick::SampleLips,
                 TrainingClick::SampleHair})
    clickCombo_->addItem(QString("Click on the frame: ") + clickName(c), static_cast<int>(c));
  auto* mark = new QPushButton("Mark this frame", tw);
  connect(mark, &QPushButton::clicked, this, [this] { markFrame(); });
  auto* unmark = new QPushButton("Remove this frame's marks and samples", tw);
  connect(unmark, &QPushButton::clicked, this, [this] { unmarkFrame(); });
  connect(clickCombo_, &QComboBox::currentIndexChanged, this,
          [this](int i) { clickMode_ = static_cast<TrainingClick>(clickCombo_->itemData(i).toInt()); });
  connect(trainingPoints_, &QListWidget::currentTextChanged, this,
          [this](const QString& t) { trainingPoint_ = t.section(' ', 0, 0).toStdString(); });
  auto* check = new QPushButton("Check the training", tw);
  check->setObjectName("checkTrainingButton");
  check->setToolTip(
      "Analyse each marked frame with the model trained from the marks: every point should land on "
      "its mark; and check that the colour samples separate");
  connect(check, &QPushButton::clicked, this, [this] { checkTraining(); });
  trainingCheckList_ = new QListWidget(tw);
  trainingCheckList_->setObjectName("trainingCheck");
  trainingCheckList_->setWordWrap(true);
  trainingCheckList_->setToolTip("Double-click a marked frame to show it");
  connect(trainingCheckList_, &QListWidget::itemActivated, this, [this](QListWidgetItem* it) {
    const QStringList at = it->data(Qt::UserRole).toStringList();
    if (at.size() == 2) goToFrame(at[0].toStdString(), at[1].toLongLong());
  });
  tv->addWidget(trainingInfo_);
  tv->addWidget(mark);
  tv->addWidget(unmark);
  tv->addWidget(clickCombo_);
  tv->addWidget(trainingPoints_, 2);
  tv->addWidget(check);
  tv->addWidget(trainingCheckList_, 1);
  td->setWidget(tw);
  addDockWidget(Qt::RightDockWidgetArea, td);
}

bool ExaminerWindow::checkTraining() {
  if (!session_ || trainingPath_.empty()) {
    message("open a session to check its training", true);
    return false;
  }
  if (training_.frames.empty()) {
    message("mark a frame first (Mark this frame), then check the training", true);
    return false;
  }
  QApplication::setOverrideCursor(Qt::WaitCursor);
  try {
    core::AnalysisTraining tr = training_;
    tr.sampleRegions(*session_);
    const core::HeadModel head = core::buildGenericHead();
    const core::FaceModel model = core::FaceModel::train(tr, head.landmarkPositions(core::poseFeatures()));
    trainingCheck_ = core::checkTraining(tr, model, core::sessionCamera(*session_).camera);
  } catch (const core::Error& e) {
    QApplication::restoreOverrideCursor();
    message(QString("the training can't be checked: ") + e.what(), true);
    return false;
  }
  QApplication::restoreOverrideCursor();
  trainingCheckList_->clear();
  for (const auto& f : trainingCheck_->frames) {
    auto* it =
        new QListWidgetItem(QString::fromStdString((f.found && f.pointsOff == 0 ? "OK  " : "FIX  ") + f.summary()));
    it->setData(Qt::UserRole, QStringList{QString::fromStdString(f.sentence), QString::number(f.frame)});
    if (!f.found || f.pointsOff > 0) it->setForeground(Qt::darkRed);
    trainingCheckList_->addItem(it);
  }
  for (const auto& line : trainingCheck_->findings) {
    auto* it = new QListWidgetItem(QString::fromStdString("FIX  " + line));
    it->setForeground(Qt::darkRed);
    trainingCheckList_->addItem(it);
  }
  if (trainingCheck_->ok())
    trainingCheckList_->addItem("every marked frame found with its points on the marks; the colours separate");
  message(trainingCheck_->ok() ? "training check: nothing to fix"
                               : QString("training check: %1 thing(s) to fix").arg(trainingCheck_->findings.size()),
          !trainingCheck_->ok());
  return true;
}

bool ExaminerWindow::goToFrame(const std::string& id, int64_t frame) {
  for (int i = 0; i < sentenceCount(); ++i)
    if (items_[i].id == id) {
      if (i != current_ && !selectSentence(i)) return false;
      stepFrame(static_cast<int>(frame - frame_));
      return true;
    }
  return false;
}

const core::AnalysisTraining::MarkedFrame* ExaminerWindow::markedHere() const {
  if (current_ < 0) return nullptr;
  for (const auto& m : training_.frames)
    if (m.sentence == item().id && m.frame == frame_) return &m;
  return nullptr;
}

void ExaminerWindow::setTraining(const core::AnalysisTraining& tr, bool modified) {
  training_ = tr;
  trainingModified_ = modified;
  if (trainingCheck_ && trainingCheckList_) {
    trainingCheck_.reset();
    trainingCheckList_->clear();
    trainingCheckList_->addItem("the training changed: check it again");
  }
  refreshTraining();
  showFrame();
  setWindowModified(this->modified());
}

void ExaminerWindow::refreshTraining() {
  if (trainingPath_.empty()) {
    trainingInfo_->setText("No session: the training file is a session's.");
    trainingPoints_->clear();
    return;
  }
  int skin = 0, lips = 0, hair = 0;
  for (const auto& r : training_.regions) (r.colourClass == "skin" ? skin : r.colourClass == "lips" ? lips : hair)++;
  trainingInfo_->setText(QString("%1: %2 marked frame(s); colour samples: %3 skin, %4 lips, %5 hair")
                             .arg(QString::fromStdString(trainingPath_.filename().string()))
                             .arg(training_.frames.size())
                             .arg(skin)
                             .arg(lips)
                             .arg(hair));
  const QString keep = QString::fromStdString(trainingPoint_);
  trainingPoints_->clear();
  if (const auto* m = markedHere())
    for (const auto& [name, at] : m->points)
      trainingPoints_->addItem(
          QString("%1 (%2, %3)").arg(QString::fromStdString(name)).arg(at.x, 0, 'f', 1).arg(at.y, 0, 'f', 1));
  for (int i = 0; i < trainingPoints_->count(); ++i)
    if (trainingPoints_->item(i)->text().section(' ', 0, 0) == keep) trainingPoints_->setCurrentRow(i);
}

void ExaminerWindow::pushTrainingEdit(const QString& text, const core::AnalysisTraining& after) {
  const core::AnalysisTraining before = training_;
  const bool was = trainingModified_;
  undo_.push(new FnCommand(
      text, [this, after] { setTraining(after, true); }, [this, before, was] { setTraining(before, was); }));
}

void ExaminerWindow::markFrame() {
  if (trainingPath_.empty() || current_ < 0) {
    message("open a session to edit its training file", true);
    return;
  }
  if (markedHere()) return;
  core::AnalysisTraining::MarkedFrame m;
  m.sentence = item().id;
  m.frame = frame_;
  if (track_)
    for (const auto& f : track_->frames)
      if (f.frame == frame_ && f.found)
        for (size_t i = 0; i < f.points.size() && i < track_->pointNames.size(); ++i)
          m.points.emplace_back(track_->pointNames[i], f.points[i]);
  if (m.points.empty() && !training_.frames.empty()) m.points = training_.frames.front().points;
  if (m.points.empty()) {
    message("nothing to start the marks from: analyse the sentence or mark a frame in the training file", true);
    return;
  }
  core::AnalysisTraining after = training_;
  after.frames.push_back(m);
  pushTrainingEdit("mark a frame", after);
}

void ExaminerWindow::unmarkFrame() {
  if (trainingPath_.empty() || current_ < 0) return;
  core::AnalysisTraining after = training_;
  const std::string id = item().id;
  const int64_t n = frame_;
  std::erase_if(after.frames, [&](const auto& m) { return m.sentence == id && m.frame == n; });
  std::erase_if(after.regions, [&](const auto& r) { return r.sentence == id && r.frame == n; });
  if (after.frames.size() == training_.frames.size() && after.regions.size() == training_.regions.size()) {
    message("this frame has no marks or colour samples");
    return;
  }
  pushTrainingEdit("remove a frame's marks", after);
}

void ExaminerWindow::setTrainingClick(TrainingClick mode) {
  clickMode_ = mode;
  QSignalBlocker b(clickCombo_);
  clickCombo_->setCurrentIndex(clickCombo_->findData(static_cast<int>(mode)));
}

void ExaminerWindow::selectTrainingPoint(const std::string& name) {
  trainingPoint_ = name;
  refreshTraining();
  showFrame();
}

void ExaminerWindow::trainingClickAt(QPointF image) {
  if (clickMode_ == TrainingClick::None || trainingPath_.empty() || current_ < 0) return;
  core::AnalysisTraining after = training_;
  QString what;
  if (clickMode_ == TrainingClick::SetPoint) {
    core::AnalysisTraining::MarkedFrame* m = nullptr;
    for (auto& f : after.frames)
      if (f.sentence == item().id && f.frame == frame_) m = &f;
    if (!m) {
      message("this frame is not marked: press \"Mark this frame\" first", true);
      return;
    }
    auto it =
        std::find_if(m->points.begin(), m->points.end(), [&](const auto& p) { return p.first == trainingPoint_; });
    if (it == m->points.end()) {
      message("select the point to set in the list first", true);
      return;
    }
    it->second = glm::dvec2(image.x(), image.y());
    what = QString("set %1").arg(QString::fromStdString(trainingPoint_));
  } else {
    core::AnalysisTraining::ColourRegion r;
    r.colourClass = clickMode_ == TrainingClick::SampleSkin   ? "skin"
                    : clickMode_ == TrainingClick::SampleLips ? "lips"
                                                              : "hair";
    r.sentence = item().id;
    r.frame = frame_;
    const int half = 3;
    r.rect = cv::Rect(static_cast<int>(std::lround(image.x())) - half, static_cast<int>(std::lround(image.y())) - half,
                      2 * half, 2 * half);
    after.regions.push_back(r);
    what = QString("sample %1").arg(QString::fromStdString(r.colourClass));
  }
  pushTrainingEdit(what, after);
}
}  // namespace thead::app
