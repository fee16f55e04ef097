#include "PreviewWindow.h"

#include <QAudioFormat>
#include <QAudioSink>
#include <QBuffer>
#include <QCheckBox>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QKeyEvent>
#include <QLabel>
#include <QMediaDevices>
#include <QMenuBar>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QScrollArea>
#include <QSettings>
#include <QSlider>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTableWidget>
#include <QTextBlock>
#include <QVBoxLayout>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "PreviewFormat.h"
#include "thead/base/Error.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/speech/Markup.h"
#include "thead/widgets/CurvePlotView.h"
#include "thead/widgets/FrameStrip.h"
#include "thead/widgets/FrameView.h"
#include "thead/widgets/ProgressDialog.h"
#include "thead/widgets/TimeCursor.h"

namespace thead::app {

namespace fs = std::filesystem;

namespace {

constexpr int kRecentModels = 8;  // remembered in the settings
constexpr int kStripHalf = 4;     // mouth samples either side of the cursor in the strip

}  // namespace

PreviewWindow::PreviewWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("thead synthesis preview");
  buildUi();
  timer_.setTimerType(Qt::PreciseTimer);
  connect(&outsideTimer_, &QTimer::timeout, this, [this] { guard([&] { checkOutsideChanges(); }); });
  text_->installEventFilter(this);  // Ctrl+Enter in the text box says it
  stripLater_.setSingleShot(true);
  stripLater_.setInterval(0);
  connect(&stripLater_, &QTimer::timeout, this, [this] {
    if (result_ && !playing() && !busy_) showStrip();
  });
  resynth_.setSingleShot(true);
  resynth_.setInterval(250);
  connect(&resynth_, &QTimer::timeout, this, [this] {
    if (result_) synthesize();
  });
  connect(&timer_, &QTimer::timeout, this, [this] { tick(); });
  compareTimer_.setTimerType(Qt::PreciseTimer);
  connect(&compareTimer_, &QTimer::timeout, this, [this] { compareTick(); });
}

PreviewWindow::~PreviewWindow() { stopAudio(); }

void PreviewWindow::buildUi() {
  auto* central = new QWidget;
  auto* top = new QVBoxLayout(central);
  auto* split = new QSplitter(Qt::Horizontal);
  // Left: what to say and how.
  auto* left = new QWidget;
  auto* l = new QVBoxLayout(left);
  text_ = new QPlainTextEdit;
  text_->setPlaceholderText(
      "Type a sentence (\\!si=300 for a pause, Expr(mouth, smile_1, 1300, 60) for an expression), "
      "then Ctrl+Enter");
  text_->setObjectName("text");
  markupLabel_ = new QLabel;
  markupLabel_->setWordWrap(true);
  markupLabel_->setObjectName("markup");
  connect(text_, &QPlainTextEdit::textChanged, this, [this] { checkMarkup(); });
  l->addWidget(new QLabel("Text"));
  text_->setMaximumHeight(140);
  l->addWidget(text_);
  l->addWidget(markupLabel_);
  auto* controls = new QHBoxLayout;
  voice_ = new QComboBox;
  for (const char* v : {"kal16", "slt", "rms", "awb"}) voice_->addItem(v);
  voice_->setToolTip("TTS voice (default kal16)");
  rendererBox_ = new QComboBox;
  rendererBox_->setObjectName("renderer");
  rendererBox_->addItem("2.5d", "2.5d");
  rendererBox_->addItem("3d", "3d");
  rendererBox_->setToolTip("2.5D: recorded base frames with the parts overlaid (default); 3D: the head model");
  seed_ = new QSpinBox;
  seed_->setRange(0, 1000000);
  seed_->setValue(1);
  seed_->setToolTip("seed of head motion, blinks and base frames (default 1): the same seed, the same video");
  headMotion_ = new QCheckBox("head motion");
  headMotion_->setChecked(true);
  headMotion_->setToolTip("3D renderer: head motion from the prosody (off: a still head)");
  controls->addWidget(new QLabel("voice"));
  controls->addWidget(voice_);
  controls->addWidget(new QLabel("renderer"));
  controls->addWidget(rendererBox_);
  controls->addWidget(new QLabel("seed"));
  controls->addWidget(seed_);
  l->addLayout(controls);
  blinks_ = new QCheckBox("blinks");
  blinks_->setObjectName("blinks");
  blinks_->setChecked(true);
  blinks_->setToolTip("blinks (off: the eyes stay open)");
  auto* controls2 = new QHBoxLayout;
  controls2->addWidget(headMotion_);
  controls2->addWidget(blinks_);
  controls2->addStretch(1);
  l->addLayout(controls2);
  sayButton_ = new QPushButton("Say (Ctrl+Enter)");
  connect(sayButton_, &QPushButton::clicked, this, [this] { synthesize(); });
  l->addWidget(sayButton_);
  l->addStretch(1);
  left->setMaximumWidth(420);
  split->addWidget(left);
  // Centre: the picture and the transport.
  auto* centre = new QWidget;
  auto* c = new QVBoxLayout(centre);
  view_ = new widgets::FrameView;
  c->addWidget(view_, 1);
  auto* transport = new QHBoxLayout;
  playButton_ = new QPushButton("Play");
  playButton_->setToolTip("play / pause (Space)");
  connect(playButton_, &QPushButton::clicked, this, [this] { playing() ? pause() : play(); });
  auto* playSelected = new QPushButton("Play selection");
  playSelected->setToolTip("play the segments selected in the path table (Shift+Space)");
  connect(playSelected, &QPushButton::clicked, this, [this] { playSelection(); });
  loopBox_ = new QCheckBox("loop");
  connect(loopBox_, &QCheckBox::toggled, this, [this](bool on) { loop_ = on; });
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setObjectName("scrub");
  slider_->setEnabled(false);
  connect(slider_, &QSlider::valueChanged, this, [this](int v) {
    if (v != current_) showFrame(v);
  });
  frameLabel_ = new QLabel("no sentence yet");
  transport->addWidget(playButton_);
  transport->addWidget(playSelected);
  transport->addWidget(loopBox_);
  transport->addWidget(slider_, 1);
  transport->addWidget(frameLabel_);
  c->addLayout(transport);
  sourceLabel_ = new QLabel;
  c->addWidget(sourceLabel_);
  strip_ = new widgets::FrameStrip;
  strip_->setToolTip("the chosen mouth samples around the cursor; a click moves to one");
  connect(strip_, &widgets::FrameStrip::frameClicked, this, [this](int i) {
    if (result_) showFrame(current_ - kStripHalf + i);
  });
  c->addWidget(strip_);
  split->addWidget(centre);
  split->setStretchFactor(1, 1);
  top->addWidget(split, 3);
  // Bottom: why it looks as it does.
  auto* bottom = new QSplitter(Qt::Horizontal);
  curve_ = new widgets::CurvePlotView;
  bottom->addWidget(curve_);
  path_ = new QTableWidget(0, 6);
  path_->setHorizontalHeaderLabels(
      {"#", "recorded sentence", "its frames", "shown at frames", "target cost", "concat. cost"});
  path_->verticalHeader()->hide();
  path_->horizontalHeader()->setStretchLastSection(true);
  path_->setSelectionBehavior(QAbstractItemView::SelectRows);
  path_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  connect(path_, &QTableWidget::cellClicked, this, [this](int row, int) {
    if (!result_ || row < 0 || row >= static_cast<int>(result_->segments.size())) return;
    showFrame(result_->segments[row].firstFrame);
    showSource(row);
  });
  bottom->addWidget(path_);
  auto* source = new QWidget;
  auto* sl = new QVBoxLayout(source);
  sourceCaption_ = new QLabel("click a segment: the recorded frame it came from");
  sourceCaption_->setWordWrap(true);
  sourceView_ = new widgets::FrameView;
  sourceView_->setMinimumSize(180, 140);
  sl->addWidget(sourceCaption_);
  sl->addWidget(sourceView_, 1);
  bottom->addWidget(source);
  bottom->setStretchFactor(0, 4);
  bottom->setStretchFactor(1, 3);
  bottom->setStretchFactor(2, 2);
  top->addWidget(bottom, 2);
  setCentralWidget(central);
  cursor_ = new widgets::TimeCursor(this);
  cursor_->bind(curve_);
  connect(cursor_, &widgets::TimeCursor::moved, this, [this](double s) {
    if (!result_) return;
    const int f = core::frameAtTime(result_->plan.fps, static_cast<int>(result_->frames.size()), s);
    if (f != current_) showFrame(f);
  });
  buildSearchDock();
  buildCompareDock();
  auto* file = menuBar()->addMenu("&File");
  file->addAction("&Open model...", this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Open a talent model");
    if (!d.isEmpty()) guard([&] { openModel(d.toStdString()); });
  });
  auto* recent = file->addMenu("Open &recent");
  connect(recent, &QMenu::aboutToShow, this, [this, recent] {
    recent->clear();
    for (const QString& m : QSettings("thead", "thead-preview").value("recentModels").toStringList())
      recent->addAction(m, this, [this, m] { guard([&] { openModel(m.toStdString()); }); });
  });
  file->addAction("Re&open model", QKeySequence(Qt::Key_F5), this, [this] {
    guard([&] {
      if (modelDir_.empty()) throw core::DataError("no model is open");
      openModel(modelDir_);
    });
  });
  file->addAction("&Export video...", this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Export the sentence", "sentence.mp4", "MP4 video (*.mp4)");
    if (!f.isEmpty()) exportVideo(f.toStdString());
  });
  file->addAction("Export animation &script...", this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Export the animation script", "script.json", "JSON (*.json)");
    if (!f.isEmpty()) exportScript(f.toStdString());
  });
  file->addAction("&Load search settings...", this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Load search settings", {}, "Search settings (*.json)");
    if (!f.isEmpty()) guard([&] { loadSettings(f.toStdString()); });
  });
  file->addAction("&Save search settings...", this, [this] {
    const QString f =
        QFileDialog::getSaveFileName(this, "Save search settings", "search.json", "Search settings (*.json)");
    if (!f.isEmpty()) guard([&] { saveSettings(f.toStdString()); });
  });
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);
  auto* view = menuBar()->addMenu("&View");
  for (auto* dock : findChildren<QDockWidget*>()) view->addAction(dock->toggleViewAction());
  statusBar()->showMessage("open a model: thead-preview MODEL");
  resize(1280, 860);
}

bool PreviewWindow::openModel(const fs::path& dir) {
  requireIdle();
  if (!fs::is_directory(dir))
    throw core::IoError("not a model folder: it does not exist", core::ErrorContext::inFile(dir));
  const fs::path headDir = mesh::modelHeadDir(dir);
  std::unique_ptr<core::TalkingHead> head;
  {
    const BusyScope busy(busy_);
    widgets::runWithProgress(
        this, "Opening the model",
        [&](core::ProgressSink& p) {
          if (auto h = core::TalkingHead::open(dir, mesh::readHeadModel(headDir), p))
            head = std::make_unique<core::TalkingHead>(std::move(*h));
        },
        nullptr, progressDelayMs_);
  }
  if (!head) {
    message("opening cancelled: nothing changed");
    return false;
  }
  pause();
  // Nothing of the last model stays: its results, the kept A, their renderers (which refer to it).
  result_.reset(), frames_.clear(), renderer_.reset(), current_ = -1;
  a_.reset(), showingA_ = false;
  sourceRenderer_.reset();
  sourceView_->setImage(QImage());
  abLabel_->setText("A/B: nothing kept");
  path_->setRowCount(0);
  curve_->setCurves({});
  view_->setImage(QImage());
  slider_->setEnabled(false);
  frameLabel_->setText("no sentence yet");
  head_ = std::move(head);
  modelDir_ = dir;
  if (!head_->hasBaseFace()) rendererBox_->setCurrentIndex(1);
  comparison_.reset(), compareRenderer_.reset(), comparedFrame_ = -1;
  compareSentence_->clear();
  for (const std::string& id : head_->selection().sequenceNames) compareSentence_->addItem(QString::fromStdString(id));
  QSettings settings("thead", "thead-preview");
  QStringList recent = settings.value("recentModels").toStringList();
  recent.removeAll(QString::fromStdString(dir.string()));
  recent.prepend(QString::fromStdString(dir.string()));
  while (recent.size() > kRecentModels) recent.removeLast();
  settings.setValue("recentModels", recent);
  setWindowTitle(QString("thead synthesis preview: %1").arg(QString::fromStdString(dir.filename().string())));
  message(QString("model %1: %2 frames, %3x%4")
              .arg(QString::fromStdString(dir.string()))
              .arg(head_->frames().size())
              .arg(head_->camera().width)
              .arg(head_->camera().height));
  outsideTimer_.start(kOutsideCheckMs);
  return true;
}

bool PreviewWindow::checkOutsideChanges() {
  if (!head_ || busy_ || !head_->database().changedElsewhere()) return false;
  message("the model was changed by another program: File > Reopen (F5) synthesizes with its edits");
  return true;
}

void PreviewWindow::requireIdle() const {
  if (busy_) throw core::DataError("still busy with the last request: wait for it or cancel it");
}

void PreviewWindow::setText(const QString& text) { text_->setPlainText(text); }

void PreviewWindow::checkMarkup() {
  const std::string t = text_->toPlainText().toStdString();
  QList<QTextEdit::ExtraSelection> marks;
  try {
    core::parseMarkup(t);
    markupProblem_.clear();
    markupLabel_->clear();
  } catch (const core::Error& e) {
    markupProblem_ = QString::fromStdString(e.message());
    markupLabel_->setText("<span style='color:#b00020'>" + markupProblem_.toHtmlEscaped() + "</span>");
    // Mark the marker the message quotes (between the first pair of quotes), else from the first
    // backslash or Expr( on.
    const std::string m = e.message();
    size_t at = std::string::npos, len = 0;
    const size_t q0 = m.find('"'), q1 = q0 == std::string::npos ? q0 : m.find('"', q0 + 1);
    if (q1 != std::string::npos && q1 > q0 + 1) {
      at = t.find(m.substr(q0 + 1, q1 - q0 - 1)), len = q1 - q0 - 1;
    }
    if (at == std::string::npos) {
      at = std::min(t.find('\\'), t.find("Expr("));
      len = at == std::string::npos ? 0 : t.size() - at;
    }
    if (at != std::string::npos) {
      QTextEdit::ExtraSelection sel;
      sel.format.setUnderlineStyle(QTextCharFormat::WaveUnderline);
      sel.format.setUnderlineColor(QColor("#b00020"));
      sel.format.setBackground(QColor(255, 230, 230));
      sel.cursor = QTextCursor(text_->document());
      sel.cursor.setPosition(QString::fromStdString(t.substr(0, at)).size());
      sel.cursor.setPosition(QString::fromStdString(t.substr(0, at + len)).size(), QTextCursor::KeepAnchor);
      marks.push_back(sel);
    }
  }
  text_->setExtraSelections(marks);
}

bool PreviewWindow::exportVideo(const fs::path& out) {
  return guard([&] {
    if (!result_) throw core::DataError("synthesize a sentence first (Ctrl+Enter)");
    requireIdle();
    if (showingA_) throw core::DataError("showing A: flip back to B (the latest) to export it, or synthesize A again");
    pause();
    const core::SynthesisOptions o = options();
    core::SynthesisReport report;
    const BusyScope busy(busy_);
    const widgets::ProgressOutcome done =
        widgets::runWithProgress(this, "Exporting the video", [&](core::ProgressSink& p) {
          report = core::synthesizeVideo(*head_, core::SpeechInput::fromText(synthesizedText_), o, out, p);
        });
    if (done.cancelled || report.cancelled) {
      message("export cancelled: nothing written");
      return;
    }
    message(QString("exported %1: %2")
                .arg(QString::fromStdString(out.string()))
                .arg(QString::fromStdString(report.summary())));
  });
}

bool PreviewWindow::exportScript(const fs::path& file) {
  return guard([&] {
    if (!result_) throw core::DataError("synthesize a sentence first (Ctrl+Enter)");
    core::writeAnimationScript(result_->plan, *head_, file);
    message(QString("animation script written to %1").arg(QString::fromStdString(file.string())));
  });
}

core::SynthesisOptions PreviewWindow::options() const {
  core::SynthesisOptions o;
  o.selection = settings_.selection;
  o.transitions = settings_.transitions;
  o.fps = head_ && head_->selection().fps > 0 ? head_->selection().fps : 30;
  o.seed = static_cast<uint64_t>(seed_->value());
  o.renderer = rendererBox_->currentData().toString() == "3d" ? core::HeadRendererKind::ThreeD
                                                              : core::HeadRendererKind::TwoAndHalfD;
  o.tts.voice = core::ttsVoiceFromName(voice_->currentText().toStdString()).value_or(core::TtsVoice::Kal16);
  if (!headMotion_->isChecked()) o.prosody.motionScale = 0;
  o.blinks.enabled = blinks_->isChecked();
  return o;
}

bool PreviewWindow::synthesize() {
  return guard([&] {
    if (!head_) throw core::DataError("open a model first (File > Open, or thead-preview MODEL)");
    requireIdle();
    if (!markupProblem_.isEmpty()) throw core::DataError("fix the markup first: " + markupProblem_.toStdString());
    const std::string text = text_->toPlainText().trimmed().toStdString();
    if (text.empty()) throw core::DataError("type something to say");
    const auto t0 = std::chrono::steady_clock::now();
    pause();
    if (showingA_) {  // a synthesis is always B, with the settings on screen
      const core::SearchSettings edited = settings_;
      flipAB();
      settings_ = edited;
      syncSettingControls();
    }
    core::SynthesisOptions o = options();
    std::string why;
    if (!o.isValid(&why)) throw core::DataError(why);
    core::PreviewResult r;
    widgets::ProgressOutcome outcome;
    {
      const BusyScope busy(busy_);
      stripLater_.stop();
      outcome = widgets::runWithProgress(
          this, "Synthesizing",
          [&](core::ProgressSink& p) { r = core::planPreview(*head_, core::SpeechInput::fromText(text), o, &p); },
          nullptr, progressDelayMs_);
    }
    // Cancel pressed, even as the work was finishing: nothing changes, as the user asked.
    if (r.cancelled || outcome.cancelled) throw core::DataError("synthesis cancelled: nothing changed");
    if (r.frames.empty()) throw core::DataError("the text gave no frames (nothing to say)");
    renderer_ = core::makeHeadRenderer(*head_, o.renderer);
    result_ = std::move(r);
    synthesizedText_ = text;
    frames_.assign(result_->frames.size(), QImage());
    rangeFirst_ = 0, rangeLast_ = -1;
    showResult();
    current_ = -1;
    showFrame(0);
    firstFrameSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    message(QString("%1; first frame after %2 s")
                .arg(QString::fromStdString(result_->summary()))
                .arg(num(firstFrameSeconds_)));
  });
}

void PreviewWindow::showResult() {
  const core::PreviewResult& r = *result_;
  std::vector<double> t, chosen, target, followed;
  for (const auto& f : r.frames)
    t.push_back(f.timeS), chosen.push_back(f.openingMm), target.push_back(f.targetOpeningMm),
        followed.push_back(f.searchTargetMm);
  std::vector<widgets::Curve> curves;
  curves.push_back({"context means, mm", QColor(170, 170, 170), t, target, 0});
  curves.push_back({"trajectory the search followed, mm", QColor(40, 90, 200), t, followed, 0});
  curves.push_back({"chosen samples, mm", QColor(200, 40, 40), t, chosen, 0});
  curve_->setCurves(std::move(curves));
  if (const core::Tier* phones = r.plan.timeline.phones()) curve_->setPhones(*phones);
  curve_->setVisibleRange({core::Seconds(0.0), core::Seconds(r.frames.size() / r.plan.fps)});
  path_->setRowCount(static_cast<int>(r.segments.size()));
  for (int i = 0; i < static_cast<int>(r.segments.size()); ++i) {
    const core::PreviewSegment& s = r.segments[i];
    const QStringList cells = {QString::number(i + 1),
                               QString::fromStdString(s.sentence),
                               QString("%1-%2").arg(s.firstRecordedFrame).arg(s.lastRecordedFrame),
                               QString("%1-%2").arg(s.firstFrame).arg(s.lastFrame),
                               num(s.targetCost, 3),
                               num(s.concatCost, 3)};
    for (int k = 0; k < cells.size(); ++k) path_->setItem(i, k, new QTableWidgetItem(cells[k]));
  }
  path_->resizeColumnsToContents();
  slider_->blockSignals(true);
  slider_->setRange(0, static_cast<int>(r.frames.size()) - 1);
  slider_->setEnabled(true);
  slider_->blockSignals(false);
  dropped_ = 0;
}

void PreviewWindow::showFrame(int frame) {
  if (!result_ || result_->frames.empty()) return;
  frame = std::clamp(frame, 0, static_cast<int>(result_->frames.size()) - 1);
  if (frame == current_) return;
  current_ = frame;
  guard([&] {
    QImage& img = frames_[frame];
    if (img.isNull()) {
      const cv::Mat bgr = renderer_->render(result_->plan.frames[frame]);
      img = widgets::imageFromBgr(bgr.data, bgr.cols, bgr.rows, bgr.step);
    }
    view_->setImage(img);
  });
  const core::PreviewFrame& f = result_->frames[frame];
  slider_->blockSignals(true);
  slider_->setValue(frame);
  slider_->blockSignals(false);
  cursor_->setTime(core::Seconds(f.timeS));
  frameLabel_->setText(QString("frame %1 / %2, %3 s%4")
                           .arg(frame)
                           .arg(result_->frames.size())
                           .arg(num(f.timeS))
                           .arg(dropped_ > 0 ? QString(", %1 dropped").arg(dropped_) : QString()));
  sourceLabel_->setText(QString("/%1/: mouth from %2 frame %3 (segment %4), opening %5 mm (followed %9, context "
                                "means %6), target cost %7, concatenation %8")
                            .arg(QString::fromStdString(std::string(core::phonemeName(f.target))))
                            .arg(QString::fromStdString(f.sentence))
                            .arg(f.recordedFrame)
                            .arg(f.segment + 1)
                            .arg(num(f.openingMm))
                            .arg(num(f.targetOpeningMm))
                            .arg(num(f.targetCost, 3))
                            .arg(num(f.concatCost, 3))
                            .arg(num(f.searchTargetMm)));
  if (f.segment >= 0 && path_->currentRow() != f.segment) {
    // The segment shown becomes the table's current row; while a selection plays, the selection
    // stays as the technician made it (it is what loops).
    const QModelIndex at = path_->model()->index(f.segment, 0);
    auto* sel = path_->selectionModel();
    if (rangeLast_ >= 0)
      sel->setCurrentIndex(at, QItemSelectionModel::NoUpdate);
    else
      sel->setCurrentIndex(at, QItemSelectionModel::ClearAndSelect | QItemSelectionModel::Rows);
  }
  // After the picture is on screen; not while playing (nine samples decoded a frame would drop frames).
  if (!playing()) stripLater_.start();
}

void PreviewWindow::showStrip() {
  std::vector<widgets::StripFrame> frames;
  const int n = static_cast<int>(result_->frames.size());
  for (int i = current_ - kStripHalf; i <= current_ + kStripHalf; ++i) {
    widgets::StripFrame sf;
    if (i >= 0 && i < n && result_->frames[i].mouth >= 0) {
      const core::PreviewFrame& f = result_->frames[i];
      if (const auto m = head_->database().sample(core::parts::kMouth, f.mouth))
        sf.image = widgets::imageFromBgr(m->data, m->cols, m->rows, m->step);
      sf.caption = QString("%1 /%2/").arg(i).arg(QString::fromStdString(std::string(core::phonemeName(f.target))));
      sf.marked = i == current_;
    }
    frames.push_back(std::move(sf));
  }
  strip_->setFrames(std::move(frames));
  strip_->setCurrent(kStripHalf);
}

void PreviewWindow::showSource(int segment) {
  guard([&] {
    if (!result_ || segment < 0 || segment >= static_cast<int>(result_->segments.size())) return;
    const core::PreviewSegment& s = result_->segments[segment];
    const int64_t id = result_->frames[s.firstFrame].mouth;
    if (id < 0) return;
    cv::Mat bgr;
    if (head_->hasBaseCrop(head_->frame(id))) {
      if (!sourceRenderer_) sourceRenderer_ = core::makeHeadRenderer(*head_, core::HeadRendererKind::TwoAndHalfD);
      core::PlayerFrame f;
      f.mouth = f.base = id;  // the recorded frame as the model holds it
      bgr = sourceRenderer_->render(f);
    } else if (const auto m = head_->database().sample(core::parts::kMouth, id)) {
      bgr = *m;
    }
    if (!bgr.empty()) sourceView_->setImage(widgets::imageFromBgr(bgr.data, bgr.cols, bgr.rows, bgr.step));
    sourceCaption_->setText(QString("segment %1: %2 frame %3 (to %4)")
                                .arg(segment + 1)
                                .arg(QString::fromStdString(s.sentence))
                                .arg(s.firstRecordedFrame)
                                .arg(s.lastRecordedFrame));
  });
}

void PreviewWindow::play() {
  if (!result_ || playing()) return;
  pauseComparison();
  if (rangeLast_ >= 0 && (current_ < rangeFirst_ || current_ > rangeLast_))
    rangeFirst_ = 0, rangeLast_ = -1;  // moved off the selection: the sentence plays
  const int last = rangeLast_ >= 0 ? rangeLast_ : static_cast<int>(result_->frames.size()) - 1;
  if (current_ >= last) showFrame(rangeFirst_);
  startPlayback(result_->frames[current_].timeS, timer_, result_->plan.fps, result_->plan.audio);
  playButton_->setText("Pause");
}

bool PreviewWindow::playSelection() {
  if (!result_) return false;
  int first = -1, last = -1;
  for (const QModelIndex& row : path_->selectionModel()->selectedRows()) {
    const auto& s = result_->segments[static_cast<size_t>(row.row())];
    first = first < 0 ? s.firstFrame : std::min(first, s.firstFrame);
    last = std::max(last, s.lastFrame);
  }
  if (first < 0) {
    message("select segments in the path table to play them (Shift+Space)");
    return false;
  }
  pause();
  rangeFirst_ = first, rangeLast_ = last;
  showFrame(first);
  play();
  return true;
}

void PreviewWindow::startPlayback(double fromSeconds, QTimer& timer, double fps, const core::AudioBuffer& sound) {
  startAudio(sound, fromSeconds);
  clockStart_ = fromSeconds;
  clock_.start();
  timer.start(std::max(1, static_cast<int>(500 / fps)));  // twice a frame
}

void PreviewWindow::pause() {
  const bool was = timer_.isActive();
  timer_.stop();
  if (was) stopAudio();
  if (was && result_) stripLater_.start();
  if (playButton_) playButton_->setText("Play");
}

void PreviewWindow::setLoop(bool loop) { loopBox_->setChecked(loop); }

double PreviewWindow::clockSeconds() const {
  if (sink_) return clockStart_ + sink_->processedUSecs() / 1e6;
  return clockStart_ + clock_.nsecsElapsed() / 1e9;
}

void PreviewWindow::tick() {
  const int n = static_cast<int>(result_->frames.size());
  const int last = rangeLast_ >= 0 ? std::min(rangeLast_, n - 1) : n - 1;
  const double t = clockSeconds();
  const int f = core::frameAtTime(result_->plan.fps, n, t);
  if (t >= (last + 1) / result_->plan.fps) {
    if (loop_) {
      pause();
      showFrame(rangeFirst_);
      play();
      return;
    }
    showFrame(last);
    pause();
    rangeFirst_ = 0, rangeLast_ = -1;  // the selection played: Space plays the sentence again
    return;
  }
  if (f > current_ + 1) dropped_ += f - current_ - 1;
  showFrame(f);
}

void PreviewWindow::startAudio(const core::AudioBuffer& a, double fromSeconds) {
  stopAudio();
  if (a.samples.empty()) return;                            // no sound: the timer is the clock
  if (qEnvironmentVariableIsSet("THEAD_NO_AUDIO")) return;  // the timer is the clock
  const QAudioDevice device = QMediaDevices::defaultAudioOutput();
  if (device.isNull()) return;
  QAudioFormat fmt;
  fmt.setSampleRate(a.sampleRate);
  fmt.setChannelCount(a.channels);
  fmt.setSampleFormat(QAudioFormat::Int16);
  if (!device.isFormatSupported(fmt)) return;
  const int64_t first = std::clamp<int64_t>(a.sampleAt(core::Seconds(fromSeconds)), 0, a.frameCount());
  pcm_.resize(static_cast<qsizetype>((a.frameCount() - first) * a.channels * 2));
  auto* out = reinterpret_cast<int16_t*>(pcm_.data());
  for (int64_t i = first * a.channels, k = 0; i < static_cast<int64_t>(a.samples.size()); ++i, ++k)
    out[k] = static_cast<int16_t>(std::clamp(a.samples[i], -1.0f, 1.0f) * 32767.0f);
  pcmDevice_ = new QBuffer(&pcm_, this);
  pcmDevice_->open(QIODevice::ReadOnly);
  sink_ = new QAudioSink(device, fmt, this);
  sink_->start(pcmDevice_);
}

void PreviewWindow::stopAudio() {
  if (sink_) {
    sink_->stop();
    sink_->deleteLater();
    sink_ = nullptr;
  }
  if (pcmDevice_) {
    pcmDevice_->close();
    pcmDevice_->deleteLater();
    pcmDevice_ = nullptr;
  }
}

namespace {
bool isCtrlEnter(const QKeyEvent* e) {
  return (e->key() == Qt::Key_Return || e->key() == Qt::Key_Enter) && (e->modifiers() & Qt::ControlModifier);
}
}  // namespace

bool PreviewWindow::eventFilter(QObject* watched, QEvent* event) {
  if (watched == text_ && event->type() == QEvent::KeyPress && isCtrlEnter(static_cast<QKeyEvent*>(event))) {
    synthesize();
    return true;
  }
  return QMainWindow::eventFilter(watched, event);
}

void PreviewWindow::keyPressEvent(QKeyEvent* e) {
  if (busy_) return;  // a job's progress bar is up (or about to be)
  if (isCtrlEnter(e)) {
    synthesize();
    return;
  }
  if (text_->hasFocus()) return QMainWindow::keyPressEvent(e);
  switch (e->key()) {
    case Qt::Key_Space:
      if (e->modifiers() & Qt::ShiftModifier)
        playSelection();
      else
        playing() ? pause() : play();
      return;
    case Qt::Key_Right:
      pause();
      showFrame(current_ + 1);
      return;
    case Qt::Key_Left:
      pause();
      showFrame(current_ - 1);
      return;
    case Qt::Key_Home:
      showFrame(0);
      return;
    case Qt::Key_B:
      flipAB();
      return;
    default:
      QMainWindow::keyPressEvent(e);
  }
}

void PreviewWindow::message(const QString& text, bool error) {
  lastMessage_ = text;
  widgets::tell(this, windowTitle(), text, error);
}

}  // namespace thead::app
