#include "ExaminerWindow.h"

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

#include "FnCommand.h"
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

namespace {

QImage bgrImage(const cv::Mat& m) {
  return m.empty() ? QImage() : widgets::imageFromBgr(m.data, m.cols, m.rows, m.step);
}

}  // namespace

ExaminerWindow::ExaminerWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("thead examiner");
  buildUi();
  buildActions();
  resize(1280, 900);
}

ExaminerWindow::~ExaminerWindow() {
  if (sink_) sink_->stop();
}

void ExaminerWindow::buildUi() {
  cursor_ = new widgets::TimeCursor(this);
  auto* centre = new QWidget(this);
  auto* v = new QVBoxLayout(centre);
  frameView_ = new widgets::FrameView(centre);
  frameView_->setShowNames(false);
  wave_ = new widgets::WaveformView(centre);
  timeline_ = new widgets::TimelineView(centre);
  timeline_->setEditable(true);
  curves_ = new widgets::CurvePlotView(centre);
  curves_->setMinimumHeight(150);
  position_ = new QLabel(centre);
  position_->setObjectName("position");
  v->addWidget(frameView_, 5);
  v->addWidget(position_);
  v->addWidget(wave_, 2);
  v->addWidget(timeline_);
  v->addWidget(curves_, 2);
  setCentralWidget(centre);
  cursor_->bind(wave_);
  cursor_->bind(timeline_);
  cursor_->bind(curves_);
  connect(cursor_, &widgets::TimeCursor::moved, this, [this](double) { showFrame(); });
  // The waveform's context sets the range of the timeline and the curves.
  connect(wave_, &widgets::WaveformView::visibleRangeChanged, this, [this](double a, double b) {
    timeline_->setVisibleRange({Seconds(a), Seconds(b)});
    curves_->setVisibleRange({Seconds(a), Seconds(b)});
  });
  connect(wave_, &widgets::WaveformView::selectionChanged, this, [this](double a, double b) {
    play({Seconds(a), Seconds(b)});
  });
  connect(timeline_, &widgets::TimelineView::boundaryDragged, this,
          [this](const QString& tier, double from, double to) {
            moveBoundary(tier.toStdString(), Seconds(from), Seconds(to));
          });
  connect(timeline_, &widgets::TimelineView::labelEdited, this,
          [this](const QString& tier, int index, const QString& text) {
            relabel(tier.toStdString(), index, text.toStdString());
          });
  connect(frameView_, &widgets::FrameView::imageClicked, this, [this](QPointF p) { trainingClickAt(p); });

  // Sentences.
  auto* sentences = new QDockWidget("Sentences", this);
  sentences->setObjectName("sentencesDock");
  sentenceList_ = new QListWidget(sentences);
  sentences->setWidget(sentenceList_);
  addDockWidget(Qt::LeftDockWidgetArea, sentences);
  connect(sentenceList_, &QListWidget::currentRowChanged, this, [this](int row) {
    if (row >= 0 && row != current_) selectSentence(row);
  });

  buildOffsetDock();
  buildTrainingDock();
  statusBar();
}

void ExaminerWindow::buildActions() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("&Open session...", QKeySequence::Open, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Open a session folder");
    if (!dir.isEmpty()) guard([&] { openSession(dir.toStdString()); });
  });
  file->addAction("Open &files (video, audio, labels)...", this, [this] {
    const QString v = QFileDialog::getOpenFileName(this, "Video");
    if (v.isEmpty()) return;
    const QString a = QFileDialog::getOpenFileName(this, "Audio (cancel: the video's sound)");
    const QString l = QFileDialog::getOpenFileName(this, "Labels (.phn, .TextGrid, ...)");
    if (!l.isEmpty()) guard([&] { openFiles(v.toStdString(), a.toStdString(), l.toStdString()); });
  });
  file->addAction("&Save", QKeySequence::Save, this, [this] { save(); });
  file->addAction("&Export TextGrid...", QKeySequence(Qt::CTRL | Qt::Key_E), this, [this] {
    if (current_ < 0) return;
    const QString p = QFileDialog::getSaveFileName(
        this, "Export TextGrid", QString::fromStdString(item().id + ".TextGrid"), "Praat TextGrid (*.TextGrid)");
    if (!p.isEmpty()) guard([&] { exportTextGrid(p.toStdString()); });
  });
  file->addSeparator();
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);

  QMenu* edit = menuBar()->addMenu("&Edit");
  QAction* u = undo_.createUndoAction(this, "&Undo");
  u->setShortcut(QKeySequence::Undo);
  QAction* r = undo_.createRedoAction(this, "&Redo");
  r->setShortcut(QKeySequence::Redo);
  edit->addAction(u);
  edit->addAction(r);
  connect(&undo_, &QUndoStack::cleanChanged, this, [this](bool) { setWindowModified(modified()); });

  QMenu* go = menuBar()->addMenu("&Go");
  auto add = [&](const QString& name, QKeySequence key, auto fn) {
    QAction* a = go->addAction(name, key, this, fn);
    a->setShortcutContext(Qt::WindowShortcut);
  };
  add("Next frame", QKeySequence(Qt::Key_Right), [this] { stepFrame(1); });
  add("Previous frame", QKeySequence(Qt::Key_Left), [this] { stepFrame(-1); });
  add("Next phoneme", QKeySequence(Qt::CTRL | Qt::Key_Right), [this] { stepPhone(1); });
  add("Previous phoneme", QKeySequence(Qt::CTRL | Qt::Key_Left), [this] { stepPhone(-1); });
  add("Next word", QKeySequence(Qt::ALT | Qt::Key_Right), [this] { stepWord(1); });
  add("Previous word", QKeySequence(Qt::ALT | Qt::Key_Left), [this] { stepWord(-1); });
  add("Next sentence", QKeySequence(Qt::Key_PageDown), [this] { selectSentence(current_ + 1); });
  add("Previous sentence", QKeySequence(Qt::Key_PageUp), [this] { selectSentence(current_ - 1); });
  add("Wider audio context", QKeySequence(Qt::Key_Minus), [this] { wave_->setContext(wave_->context() * 1.25); });
  add("Narrower audio context", QKeySequence(Qt::Key_Plus), [this] { wave_->setContext(wave_->context() / 1.25); });
  QAction* names = go->addAction("Show point names", QKeySequence(Qt::Key_N));
  names->setCheckable(true);
  connect(names, &QAction::toggled, this, [this](bool on) { frameView_->setShowNames(on); });
  add("Play around the cursor", QKeySequence(Qt::Key_Space), [this] {
    if (wave_->selection())
      play(*wave_->selection());
    else
      play(wave_->visibleRange());
  });
  add("Play the word", QKeySequence(Qt::SHIFT | Qt::Key_Space), [this] {
    if (const core::Tier* w = labels().words())
      if (const auto* iv = w->intervalAt(time())) play(iv->range);
  });
}

void ExaminerWindow::message(const QString& text, bool error) {
  lastMessage_ = text;
  widgets::tell(this, "thead examiner", text, error);
}

void ExaminerWindow::openSession(const fs::path& dir) {
  core::Session s = core::Session::open(dir);
  if (s.sentences().empty())
    throw core::DataError("the session has no sentences (import recordings first: thead session import)");
  std::vector<ExaminerItem> items;
  for (const auto& st : s.sentences()) {
    ExaminerItem it;
    it.id = st.id;
    it.video = s.resolve(st.video);
    it.audio = st.audio.empty() ? fs::path() : s.resolve(st.audio);
    it.labels = st.labels.empty() ? fs::path() : s.resolve(st.labels);
    it.analysis = s.analysisCsv(st.id);
    it.transcript = st.transcript;
    items.push_back(std::move(it));
  }
  session_ = std::move(s);
  items_ = std::move(items);
  edited_.clear();
  undo_.clear();
  trainingPath_ = session_->trainingFile();
  training_ = fs::exists(trainingPath_) ? core::AnalysisTraining::read(trainingPath_) : core::AnalysisTraining{};
  trainingModified_ = false;
  sentenceList_->clear();
  for (const auto& it : items_) sentenceList_->addItem(QString::fromStdString(it.id));
  setWindowTitle(QString("thead examiner - %1 [*]").arg(QString::fromStdString(session_->name())));
  current_ = -1;
  selectSentence(0);
}

void ExaminerWindow::openFiles(const fs::path& video, const fs::path& audio, const fs::path& labels) {
  ExaminerItem it;
  it.id = video.stem().string();
  it.video = fs::absolute(video);
  it.audio = audio.empty() ? fs::path() : fs::absolute(audio);
  it.labels = fs::absolute(labels);
  it.analysis = fs::path(it.video).replace_extension(".csv");
  session_.reset();
  items_ = {it};
  edited_.clear();
  undo_.clear();
  trainingPath_.clear();
  training_ = {};
  sentenceList_->clear();
  sentenceList_->addItem(QString::fromStdString(it.id));
  setWindowTitle(QString("thead examiner - %1 [*]").arg(QString::fromStdString(it.id)));
  current_ = -1;
  selectSentence(0);
}

bool ExaminerWindow::selectSentence(int index) {
  if (index < 0 || index >= sentenceCount()) return false;
  const int before = current_;
  current_ = index;
  if (!guard([&] { loadSentence(); })) {
    current_ = before;
    if (before >= 0) guard([&] { loadSentence(); });
    return false;
  }
  QSignalBlocker block(sentenceList_);
  sentenceList_->setCurrentRow(index);
  return true;
}

void ExaminerWindow::loadSentence() {
  const ExaminerItem& it = item();
  video_ = core::VideoReader::open(it.video);
  audio_ = core::decodeAudio(it.audio.empty() ? it.video : it.audio);
  if (!edited_.count(it.id)) {
    if (it.labels.empty())
      throw core::DataError("sentence \"" + it.id +
                            "\" has no labels (label the session first: thead session label SESSION)");
    edited_[it.id] = Edited{core::readLabels(it.labels), false};
  }
  track_.reset();
  if (fs::exists(it.analysis)) track_ = core::readFaceTrackCsv(it.analysis);
  wave_->setAudio(audio_.samples, audio_.sampleRate);
  refreshCurves();
  timeline_->setTimeline(labels());
  timeline_->setSnap(Seconds(0.0));
  curves_->setPhones(labels().phones() ? *labels().phones() : core::Tier::intervalTier("phones"));
  refreshPlosives();
  refreshTraining();
  frame_ = -1;
  const Seconds t = cursor_->time();
  cursor_->setTime(Seconds(0.0));
  if (t == Seconds(0.0)) showFrame();
  wave_->setContext(wave_->context());  // the other views follow the waveform's window
}

const core::LabelTimeline& ExaminerWindow::labels() const {
  static const core::LabelTimeline none;
  if (current_ < 0) return none;
  auto it = edited_.find(item().id);
  return it == edited_.end() ? none : it->second.labels;
}

int64_t ExaminerWindow::frameCount() const { return video_ ? video_->frameCount() : 0; }
double ExaminerWindow::fps() const { return video_ ? video_->info().rate.perSecond() : 25.0; }
core::Seconds ExaminerWindow::time() const { return cursor_->time(); }

core::Seconds ExaminerWindow::offset() const {
  if (!session_ || current_ < 0) return Seconds(0.0);
  const core::Sentence* s = session_->find(item().id);
  return s ? session_->avOffsetOf(*s) : Seconds(0.0);
}

void ExaminerWindow::setTime(Seconds t) {
  cursor_->setTime(t);
  wave_->setContext(wave_->context());
}

void ExaminerWindow::showFrame() {
  if (!video_) return;
  const Seconds t = cursor_->time();
  const int64_t n = std::clamp<int64_t>(static_cast<int64_t>(std::floor((t + offset()).count() * fps() + 1e-9)), 0,
                                        std::max<int64_t>(0, frameCount() - 1));
  if (n != frame_) {
    frame_ = n;
    frameView_->setImage(bgrImage(video_->frame(n)));
  }
  // Overlays: the analysis' points of this frame, the training's marks and colour samples.
  std::vector<widgets::OverlayPoint> points;
  std::vector<widgets::OverlayContour> contours;
  if (track_) {
    for (const auto& f : track_->frames)
      if (f.frame == n && f.found)
        for (size_t i = 0; i < f.points.size() && i < track_->pointNames.size(); ++i)
          points.push_back({QString::fromStdString(track_->pointNames[i]), QPointF(f.points[i].x, f.points[i].y)});
  }
  if (const auto* m = markedHere())
    for (const auto& [name, at] : m->points) {
      const double r = 2.5;
      contours.push_back({{QPointF(at.x - r, at.y - r), QPointF(at.x + r, at.y - r), QPointF(at.x + r, at.y + r),
                           QPointF(at.x - r, at.y + r)},
                          true,
                          name == trainingPoint_ ? QColor(255, 0, 255) : QColor(0, 230, 255)});
    }
  for (const auto& reg : training_.regions) {
    if (current_ < 0 || reg.sentence != item().id || reg.frame != n) continue;
    const cv::Rect& r = reg.rect;
    const QColor c = reg.colourClass == "skin"   ? QColor(255, 160, 90)
                     : reg.colourClass == "lips" ? QColor(230, 30, 60)
                                                 : QColor(90, 60, 30);
    contours.push_back({{QPointF(r.x - 0.5, r.y - 0.5), QPointF(r.x + r.width - 0.5, r.y - 0.5),
                         QPointF(r.x + r.width - 0.5, r.y + r.height - 0.5), QPointF(r.x - 0.5, r.y + r.height - 0.5)},
                        true,
                        c});
  }
  frameView_->setPoints(std::move(points));
  frameView_->setContours(std::move(contours));
  // Where we are, in words.
  QString where = QString("%1  frame %2/%3  t = %4 s")
                      .arg(QString::fromStdString(item().id))
                      .arg(n)
                      .arg(frameCount())
                      .arg(t.count(), 0, 'f', 3);
  if (const core::Tier* p = labels().phones())
    if (const auto* iv = p->intervalAt(t)) where += QString("  phone \"%1\"").arg(QString::fromStdString(iv->text));
  if (const core::Tier* w = labels().words())
    if (const auto* iv = w->intervalAt(t)) where += QString("  word \"%1\"").arg(QString::fromStdString(iv->text));
  where += QString("  offset %1 ms").arg(ms(offset()));
  position_->setText(where);
}

void ExaminerWindow::stepFrame(int delta) {
  if (!video_) return;
  const int64_t n = std::clamp<int64_t>(frame_ + delta, 0, std::max<int64_t>(0, frameCount() - 1));
  // The audio time whose frame is n: its start, a hair inside.
  setTime(Seconds((static_cast<double>(n) + 1e-6) / fps()) - offset());
}

namespace {
/// The start of the interval after (delta > 0) or before the one at t.
std::optional<Seconds> stepInterval(const core::Tier* tier, Seconds t, int delta) {
  if (!tier || tier->intervals.empty()) return std::nullopt;
  const auto& iv = tier->intervals;
  if (delta > 0) {
    for (const auto& x : iv)
      if (x.range.begin > t + core::kBoundaryTolerance) return x.range.begin;
  } else {
    for (auto it = iv.rbegin(); it != iv.rend(); ++it)
      if (it->range.begin < t - Seconds(1e-3)) {
        // From inside an interval, the previous one's start (not this one's).
        if (it->range.contains(t) && it + 1 != iv.rend()) return (it + 1)->range.begin;
        return it->range.begin;
      }
  }
  return std::nullopt;
}
}  // namespace

void ExaminerWindow::stepPhone(int delta) {
  if (auto t = stepInterval(labels().phones(), time(), delta)) setTime(*t);
}

void ExaminerWindow::stepWord(int delta) {
  if (auto t = stepInterval(labels().words(), time(), delta)) setTime(*t);
}

void ExaminerWindow::setLabels(const std::string& id, const core::LabelTimeline& tl, bool modified) {
  edited_[id] = Edited{tl, modified};
  if (current_ >= 0 && item().id == id) {
    timeline_->updateTimeline(tl);
    curves_->setPhones(tl.phones() ? *tl.phones() : core::Tier::intervalTier("phones"));
    refreshPlosives();
    showFrame();
  }
  setWindowModified(this->modified());
}

void ExaminerWindow::pushLabelEdit(const QString& text, const core::LabelTimeline& after) {
  const std::string id = item().id;
  const core::LabelTimeline before = labels();
  const bool wasModified = edited_[id].modified;
  // Undo and redo show the sentence they change.
  auto show = [this](const std::string& which) {
    if (item().id == which) return;
    const auto it = std::find_if(items_.begin(), items_.end(), [&](const ExaminerItem& x) { return x.id == which; });
    selectSentence(static_cast<int>(it - items_.begin()));
  };
  undo_.push(new FnCommand(
      text,
      [this, id, after, show] {
        show(id);
        setLabels(id, after, true);
      },
      [this, id, before, wasModified, show] {
        show(id);
        setLabels(id, before, wasModified);
      }));
}

bool ExaminerWindow::moveBoundary(const std::string& tier, Seconds from, Seconds to) {
  if (current_ < 0) return false;
  core::LabelTimeline after = labels();
  if (auto why = core::moveBoundary(after, tier, from, to)) {
    message(QString::fromStdString("Boundary not moved: " + *why), false);
    return false;
  }
  pushLabelEdit(QString("move a %1 boundary %2 ms").arg(QString::fromStdString(tier)).arg(ms(to - from)), after);
  message(QString("moved the %1 boundary at %2 s to %3 s")
              .arg(QString::fromStdString(tier))
              .arg(from.count(), 0, 'f', 3)
              .arg(to.count(), 0, 'f', 3));
  return true;
}

bool ExaminerWindow::relabel(const std::string& tier, int index, const std::string& text) {
  if (current_ < 0) return false;
  core::LabelTimeline after = labels();
  if (auto why = core::relabel(after, tier, static_cast<size_t>(std::max(0, index)), text)) {
    message(QString::fromStdString("Label not changed: " + *why), false);
    return false;
  }
  pushLabelEdit(QString("relabel as \"%1\"").arg(QString::fromStdString(text)), after);
  return true;
}

bool ExaminerWindow::modified() const {
  if (trainingModified_) return true;
  for (const auto& [id, e] : edited_)
    if (e.modified) return true;
  return false;
}

bool ExaminerWindow::save() {
  return guard([&] {
    int n = 0;
    for (auto& [id, e] : edited_) {
      if (!e.modified) continue;
      const auto it = std::find_if(items_.begin(), items_.end(), [&](const ExaminerItem& x) { return x.id == id; });
      core::LabelWriteOptions w;
      w.sentenceName = id;
      if (!core::formatForExtension(it->labels))
        w.format = core::detectFormat(it->labels, core::readTextFile(it->labels).utf8);
      core::writeLabels(e.labels, it->labels, w);
      const fs::path tg = fs::path(it->labels).replace_extension(".TextGrid");
      if (tg != it->labels && fs::exists(tg)) {
        core::LabelWriteOptions g;
        g.format = core::LabelFormat::TextGridLong;
        core::writeLabels(e.labels, tg, g);
      }
      e.modified = false;
      ++n;
    }
    if (trainingModified_ && !trainingPath_.empty()) {
      training_.write(trainingPath_);
      trainingModified_ = false;
    }
    undo_.setClean();
    setWindowModified(false);
    message(QString("saved the labels of %1 sentence(s)").arg(n));
  });
}

void ExaminerWindow::exportTextGrid(const fs::path& path) const {
  core::LabelWriteOptions g;
  g.format = core::LabelFormat::TextGridLong;
  core::writeLabels(labels(), path, g);
}

void ExaminerWindow::refreshCurves() {
  // The analysis' mouth height and width (mm) on the audio clock: frame times less the offset.
  widgets::Curve h{"mouth height (mm)", QColor(200, 40, 40), {}, {}},
      w{"mouth width (mm, right axis)", QColor(40, 90, 200), {}, {}, 1};
  if (track_)
    for (const auto& f : track_->frames) {
      const double t = f.time - offset().count();
      const double nan = std::numeric_limits<double>::quiet_NaN();
      h.times.push_back(t), w.times.push_back(t);
      h.values.push_back(f.found ? f.mouthHeightMm : nan);
      w.values.push_back(f.found ? f.mouthWidthMm : nan);
    }
  const core::TimeRange keep = curves_->visibleRange();
  curves_->setCurves({h, w});
  curves_->setVisibleRange(keep);
}

void ExaminerWindow::play(TimeRange range) {
  range.begin = std::max(range.begin, Seconds(0.0));
  range.end = std::min(range.end, audio_.duration());
  if (!(range.end > range.begin)) return;
  lastPlayed_ = range;
  const QAudioDevice dev = QMediaDevices::defaultAudioOutput();
  if (dev.isNull()) {
    message(QString("no audio output device (would play %1-%2 s)")
                .arg(range.begin.count(), 0, 'f', 3)
                .arg(range.end.count(), 0, 'f', 3));
    return;
  }
  QAudioFormat fmt;
  fmt.setSampleRate(audio_.sampleRate);
  fmt.setChannelCount(1);
  fmt.setSampleFormat(QAudioFormat::Int16);
  if (sink_) sink_->stop(), sink_->deleteLater();
  sink_ = new QAudioSink(dev, fmt, this);
  QByteArray bytes;
  const int64_t a = audio_.sampleAt(range.begin), b = std::min(audio_.frameCount(), audio_.sampleAt(range.end));
  bytes.resize(static_cast<qsizetype>((b - a) * 2));
  auto* out = reinterpret_cast<int16_t*>(bytes.data());
  for (int64_t i = a; i < b; ++i)
    out[i - a] =
        static_cast<int16_t>(std::clamp(audio_.samples[static_cast<size_t>(i * audio_.channels)], -1.0f, 1.0f) * 32767);
  delete pcm_;
  pcm_ = new QBuffer(this);
  pcm_->setData(bytes);
  pcm_->open(QIODevice::ReadOnly);
  sink_->start(pcm_);
  wave_->setSelection(range);
}

// --- training ---------------------------------------------------------------------------------

void ExaminerWindow::closeEvent(QCloseEvent* event) {
  if (!modified() || qEnvironmentVariableIsSet("THEAD_NO_DIALOGS")) {
    event->accept();
    return;
  }
  const auto answer =
      QMessageBox::question(this, "thead examiner", "Save the edited labels and training before closing?",
                            QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel);
  if (answer == QMessageBox::Cancel || (answer == QMessageBox::Save && !save()))
    event->ignore();
  else
    event->accept();
}

}  // namespace thead::app
