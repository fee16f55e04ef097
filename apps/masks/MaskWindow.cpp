#include "MaskWindow.h"

#include <QCheckBox>
#include <QComboBox>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMenuBar>
#include <QPushButton>
#include <QSlider>
#include <QSplitter>
#include <QStatusBar>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "ContourView.h"
#include "thead/base/Error.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/player/MaskPreview.h"
#include "thead/samples/AlphaMask.h"
#include "thead/widgets/FrameView.h"

namespace thead::app {

namespace fs = std::filesystem;

namespace {

constexpr int kCutListMax = 500;    // samples listed under "cut"
constexpr int kCheckerPx = 4;       // checkerboard squares, sample pixels
constexpr double kTintShare = 0.6;  // how much of the tint replaces the picture where alpha is 0

cv::Mat showAlpha(const cv::Mat& sample, const cv::Mat& alpha, bool checkerboard) {
  cv::Mat out(sample.size(), CV_8UC3);
  for (int y = 0; y < sample.rows; ++y)
    for (int x = 0; x < sample.cols; ++x) {
      const float a = alpha.at<float>(y, x);
      const cv::Vec3b s = sample.at<cv::Vec3b>(y, x);
      cv::Vec3f under;
      if (checkerboard) {
        const float g = ((x / kCheckerPx + y / kCheckerPx) % 2) ? 170.0f : 90.0f;
        under = {g, g, g};
      } else {
        under =
            cv::Vec3f(s) * static_cast<float>(1 - kTintShare) + cv::Vec3f(60, 0, 200) * static_cast<float>(kTintShare);
      }
      const cv::Vec3f v = cv::Vec3f(s) * a + under * (1 - a);
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(v[0]), cv::saturate_cast<uint8_t>(v[1]),
                                          cv::saturate_cast<uint8_t>(v[2]));
    }
  return out;
}

QImage toQImage(const cv::Mat& bgr) { return widgets::imageFromBgr(bgr.data, bgr.cols, bgr.rows, bgr.step); }

}  // namespace

MaskWindow::MaskWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("thead mask editor");
  buildUi();
  connectEditing();
  connect(&outsideTimer_, &QTimer::timeout, this, [this] { guard([&] { checkOutsideChanges(); }); });
  playTimer_.setTimerType(Qt::PreciseTimer);
  connect(&playTimer_, &QTimer::timeout, this, [this] {
    // The frame of the clock's time; the last one ends the playback.
    const int n = static_cast<int>(plan_->frames.size());
    const int f = std::min(n - 1, static_cast<int>(playClock_.nsecsElapsed() / 1e9 * plan_->fps));
    if (f != lastPlayed_)
      guard([&] {
        const cv::Mat frame = renderer_->render(plan_->frames[static_cast<size_t>(f)]);
        const cv::Rect r = region_ & cv::Rect(0, 0, frame.cols, frame.rows);
        blended_->setImage(toQImage(r.area() > 0 ? frame(r) : frame));
        ++played_, lastPlayed_ = f;
      });
    if (f >= n - 1) playTimer_.stop();
  });
}

MaskWindow::~MaskWindow() = default;

void MaskWindow::buildUi() {
  auto* central = new QWidget;
  auto* top = new QVBoxLayout(central);
  auto* bar = new QHBoxLayout;
  partBox_ = new QComboBox;
  partBox_->setObjectName("part");
  connect(partBox_, &QComboBox::textActivated, this, [this](const QString& p) { setPart(p.toStdString()); });
  jumpBox_ = new QComboBox;
  jumpBox_->addItems({"jump to ...", "the widest open mouth", "the widest smile", "the most pursed lips",
                      "the lowest jaw", "a blink"});
  connect(jumpBox_, &QComboBox::activated, this, [this](int i) {
    if (i > 0) jumpTo(static_cast<Extreme>(i - 1));
    jumpBox_->setCurrentIndex(0);
  });
  sentenceBox_ = new QComboBox;
  sentenceBox_->setObjectName("sentence-list");
  sentenceBox_->setToolTip("the first sample of a sentence");
  connect(sentenceBox_, &QComboBox::textActivated, this, [this](const QString& id) { showSentence(id.toStdString()); });
  phonemeBox_ = new QComboBox;
  phonemeBox_->setObjectName("phoneme");
  phonemeBox_->setToolTip("the next sample of a phoneme (again: the one after)");
  connect(phonemeBox_, &QComboBox::textActivated, this, [this](const QString& p) { nextOfPhoneme(p.toStdString()); });
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setObjectName("sample");
  connect(slider_, &QSlider::valueChanged, this, [this](int v) {
    if (v != sample_) showSample(v);
  });
  sampleLabel_ = new QLabel("no model");
  mirrorBox_ = new QCheckBox("mirror");
  mirrorBox_->setToolTip("edits mirrored across the part's vertical axis (on for the mouth)");
  smoothBox_ = new QCheckBox("smooth");
  smoothBox_->setObjectName("smooth");
  smoothBox_->setToolTip("the contours as smooth curves through their points (off: polygons); an edit");
  connect(smoothBox_, &QCheckBox::clicked, this, [this](bool on) { setSmooth(on); });
  checkerBox_ = new QCheckBox("checkerboard");
  checkerBox_->setToolTip("the alpha over a checkerboard (off: a red tint where the mask is transparent)");
  connect(checkerBox_, &QCheckBox::toggled, this, [this](bool on) { setCheckerboard(on); });
  bar->addWidget(new QLabel("part"));
  bar->addWidget(partBox_);
  bar->addWidget(slider_, 1);
  bar->addWidget(sampleLabel_);
  bar->addWidget(sentenceBox_);
  bar->addWidget(phonemeBox_);
  bar->addWidget(jumpBox_);
  bar->addWidget(mirrorBox_);
  bar->addWidget(smoothBox_);
  bar->addWidget(checkerBox_);
  top->addLayout(bar);
  auto* split = new QSplitter(Qt::Horizontal);
  view_ = new ContourView;
  view_->setToolTip(
      "drag a point; Shift+drag moves a contour; double-click a curve adds a point; right-click deletes one; "
      "Ctrl+wheel scales a contour");
  split->addWidget(view_);
  auto* right = new QWidget;
  auto* r = new QVBoxLayout(right);
  blended_ = new widgets::FrameView;
  blended_->setMinimumSize(320, 240);
  r->addWidget(new QLabel("the sample on a base frame through the mask (around the part)"));
  r->addWidget(blended_, 3);
  figures_ = new QLabel;
  figures_->setWordWrap(true);
  r->addWidget(figures_);
  cutList_ = new QListWidget;
  cutList_->setToolTip("the samples whose lips (an eye: lids) the mask cuts; a click shows one");
  connect(cutList_, &QListWidget::itemClicked, this, [this](QListWidgetItem* item) {
    const int64_t id = item->data(Qt::UserRole).toLongLong();
    for (size_t i = 0; i < frames_.size(); ++i)
      if (frames_[i].id == id) showSample(static_cast<int>(i));
  });
  r->addWidget(cutList_, 2);
  auto* buttons = new QHBoxLayout;
  auto* fit = new QPushButton("Fit to samples");
  fit->setToolTip("grow the contours to hold every sample's lips or lids (with a margin and a ramp)");
  connect(fit, &QPushButton::clicked, this, [this] { fitToSamples(); });
  auto* saveButton = new QPushButton("Save (Ctrl+S)");
  connect(saveButton, &QPushButton::clicked, this, [this] { this->save(); });
  auto* undoSavedButton = new QPushButton("Undo saved");
  undoSavedButton->setToolTip("the model's undo (thead db undo): the mask before the last save");
  connect(undoSavedButton, &QPushButton::clicked, this, [this] { undoSaved(); });
  auto* sayRow = new QHBoxLayout;
  auto* sentence = new QLineEdit("Bob bought a big blue bag, then Peter paid.");
  sentence->setObjectName("sentence");
  auto* play = new QPushButton("Play a sentence");
  play->setToolTip("synthesize the sentence and play it here, drawn through the edited mask (not saved)");
  connect(play, &QPushButton::clicked, this, [this, sentence] { playSentence(sentence->text()); });
  sayRow->addWidget(sentence, 1);
  sayRow->addWidget(play);
  r->addLayout(sayRow);
  buttons->addWidget(fit);
  buttons->addWidget(saveButton);
  buttons->addWidget(undoSavedButton);
  r->addLayout(buttons);
  split->addWidget(right);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  top->addWidget(split, 1);
  setCentralWidget(central);
  auto* file = menuBar()->addMenu("&File");
  file->addAction("&Open model...", this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Open a talent model");
    if (!d.isEmpty()) guard([&] { openModel(d.toStdString()); });
  });
  file->addAction("&Save mask", QKeySequence::Save, this, [this] { this->save(); });
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);
  auto* edit = menuBar()->addMenu("&Edit");
  edit->addAction("&Undo", QKeySequence::Undo, this, [this] { undo(); });
  edit->addAction("&Redo", QKeySequence::Redo, this, [this] { redo(); });
  statusBar()->showMessage("open a model: thead-masks MODEL");
  resize(1280, 800);
}

void MaskWindow::connectEditing() {
  auto which = [](int k) { return k == 0 ? core::MaskContour::Inner : core::MaskContour::Outer; };
  connect(view_, &ContourView::pointMoved, this, [=, this](int k, int i, QPointF to, bool final) {
    const core::PartContours edited =
        core::movedPoint(contours_, which(k), static_cast<size_t>(i), toMm(to), mirrorAxis());
    if (final)
      apply(edited, "move a point");
    else if (!core::contourProblem(edited))
      refresh(edited, false);  // while dragging: the alpha and blend follow
  });
  connect(view_, &ContourView::contourMoved, this, [=, this](int k, QPointF by, bool final) {
    const glm::dvec2 mm = toMm(QPointF(by.x(), by.y())) - toMm(QPointF(0, 0));
    const core::PartContours edited = core::movedContour(contours_, which(k), mm);
    if (final)
      apply(edited, k == 0 ? "move the inner contour" : "move the outer contour");
    else if (!core::contourProblem(edited))
      refresh(edited, false);
  });
  connect(view_, &ContourView::pointInserted, this, [=, this](int k, int after, QPointF at) {
    apply(core::insertedPoint(contours_, which(k), static_cast<size_t>(after), toMm(at)), "add a point");
  });
  connect(view_, &ContourView::pointRemoved, this, [=, this](int k, int i) {
    apply(core::removedPoint(contours_, which(k), static_cast<size_t>(i)), "delete a point");
  });
  connect(view_, &ContourView::contourScaled, this, [=, this](int k, double f) {
    apply(core::scaledContour(contours_, which(k), f), f > 1 ? "grow a contour" : "shrink a contour");
  });
}

void MaskWindow::openModel(const fs::path& dir) {
  if (!fs::is_directory(dir))
    throw core::IoError("not a model folder: it does not exist", core::ErrorContext::inFile(dir));
  auto db = std::make_unique<core::ModelDatabase>(core::ModelDatabase::open(dir));
  const fs::path headDir = mesh::modelHeadDir(dir);
  auto head = std::make_unique<core::TalkingHead>(core::TalkingHead::open(dir, mesh::readHeadModel(headDir)));
  db_ = std::move(db), head_ = std::move(head), modelDir_ = dir;
  frames_ = head_->frames();
  partBox_->clear();
  for (const auto& p : db_->parts())
    if (p.normalized) partBox_->addItem(QString::fromStdString(p.name));
  // The sentences in model order, the phonemes in the order of the phoneme set.
  sentenceBox_->clear(), phonemeBox_->clear();
  std::vector<bool> seen(static_cast<size_t>(core::kPhonemeCount), false);
  for (const auto& f : frames_) {
    if (sentenceBox_->count() == 0 || sentenceBox_->itemText(sentenceBox_->count() - 1).toStdString() != f.sentence)
      sentenceBox_->addItem(QString::fromStdString(f.sentence));
    seen[static_cast<size_t>(f.phoneme)] = true;
  }
  for (int k = 0; k < core::kPhonemeCount; ++k)
    if (seen[static_cast<size_t>(k)])
      phonemeBox_->addItem(QString::fromStdString(std::string(core::phonemeName(static_cast<core::Phoneme>(k)))));
  setWindowTitle(QString("thead mask editor: %1").arg(QString::fromStdString(dir.filename().string())));
  part_.clear();
  setPart(core::parts::kMouth);
  outsideTimer_.start(kOutsideCheckMs);
}

bool MaskWindow::setPart(const std::string& part) {
  return guard([&] {
    if (!db_) throw core::DataError("open a model first (File > Open, or thead-masks MODEL)");
    view_part_ = &core::maskablePart(*db_, part);
    part_ = part;
    features_.reset();
    try {
      features_.emplace(view_part_->view, &head_->head());
    } catch (const core::DataError&) {
      // a part without stored feature points: nothing to check its mask against
    }
    partBox_->setCurrentText(QString::fromStdString(part));
    mirrorBox_->setChecked(part == core::parts::kMouth);
    loadMask();
    slider_->blockSignals(true);
    slider_->setRange(0, sampleCount() - 1);
    slider_->blockSignals(false);
    sample_ = -1;
    showSample(0);
    view_->fit();
    refresh(contours_, true);
    message(QString::fromStdString(coverage_.summary(part_)));
  });
}

MaskWindow::StoredMask MaskWindow::storedMask() const {
  const auto m = db_->mask(part_);
  return {m && m->painted, m && !m->painted ? m->contours : core::PartContours{}};
}

void MaskWindow::loadMask() {
  StoredMask stored = storedMask();
  painted_ = stored.painted;
  contours_ = std::move(stored.contours);
  saved_ = contours_;
  steps_ = {contours_};
  step_ = 0;
}

void MaskWindow::showSample(int index) {
  if (!db_ || frames_.empty()) return;
  index = std::clamp(index, 0, sampleCount() - 1);
  if (index == sample_) return;
  sample_ = index;
  const QSignalBlocker quiet(slider_);
  slider_->setValue(index);
  const core::ModelFrame& f = sampleFrame();
  sampleLabel_->setText(QString("%1 frame %2 /%3/, opening %4 mm")
                            .arg(QString::fromStdString(f.sentence))
                            .arg(f.frame)
                            .arg(QString::fromStdString(std::string(core::phonemeName(f.phoneme))))
                            .arg(f.openingMm, 0, 'f', 1));
  refresh(contours_, false);
}

bool MaskWindow::showSentence(const std::string& id) {
  return guard([&] {
    for (int i = 0; i < sampleCount(); ++i)
      if (frames_[static_cast<size_t>(i)].sentence == id) {
        showSample(i);
        sentenceBox_->setCurrentText(QString::fromStdString(id));
        return;
      }
    throw core::DataError("the model has no kept frame of sentence \"" + id + "\"");
  });
}

bool MaskWindow::nextOfPhoneme(const std::string& name) {
  return guard([&] {
    const auto p = core::phonemeFromName(name);
    if (!p) throw core::DataError("\"" + name + "\" is not a phoneme of the set (docs/labels-and-phonetics.md)");
    const int n = sampleCount();
    for (int k = 1; k <= n; ++k) {
      const int i = (sample_ + k) % n;
      if (frames_[static_cast<size_t>(i)].phoneme == *p) {
        showSample(i);
        phonemeBox_->setCurrentText(QString::fromStdString(name));
        return;
      }
    }
    throw core::DataError("no kept frame of the model is of /" + name + "/");
  });
}

bool MaskWindow::jumpTo(Extreme e) {
  return guard([&] {
    if (frames_.empty()) throw core::DataError("open a model first");
    auto score = [e](const core::ModelFrame& f) {
      switch (e) {
        case Extreme::WidestOpen:
          return f.openingMm;
        case Extreme::WidestSmile:
          return f.mouthWidthMm;
        case Extreme::MostPursed:
          return -f.mouthWidthMm;
        case Extreme::LowestJaw:
          return -f.lowerLipMm;
        case Extreme::Blink:
          return -f.eyeHeightMm;
      }
      return 0.0;
    };
    int best = -1;
    for (int i = 0; i < sampleCount(); ++i) {
      const double s = score(frames_[static_cast<size_t>(i)]);
      if (std::isfinite(s) && (best < 0 || s > score(frames_[static_cast<size_t>(best)]))) best = i;
    }
    if (best < 0) throw core::DataError("no sample has that feature measured");
    showSample(best);
  });
}

QPointF MaskWindow::toImage(glm::dvec2 mm) const {
  const glm::dvec2 px = view_part_->view.toPixel(mm + view_part_->view.offsetMm);
  return {px.x - 0.5, px.y - 0.5};  // FrameView: pixel centres at integers
}

glm::dvec2 MaskWindow::toMm(QPointF image) const {
  return view_part_->view.toMm({image.x() + 0.5, image.y() + 0.5}) - view_part_->view.offsetMm;
}

void MaskWindow::refresh(const core::PartContours& shown, bool coverageToo) {
  if (!db_ || !view_part_) return;
  guard([&] {
    const core::PartView& v = view_part_->view;
    alpha_ = painted_ || shown.inner.empty() ? db_->maskAlpha(part_) : core::partAlpha(shown, v);
    const core::ModelFrame& f = sampleFrame();
    const auto sample = db_->sample(part_, f.id);
    if (!sample) throw core::DataError("the model has no " + part_ + " sample of this frame");
    view_->setImage(toQImage(showAlpha(*sample, alpha_, checkerboard_)));
    std::array<std::vector<QPointF>, 2> px, curves;
    for (const auto& p : shown.inner) px[0].push_back(toImage(p));
    for (const auto& p : shown.outer) px[1].push_back(toImage(p));
    for (const auto& p : shown.innerCurve()) curves[0].push_back(toImage(p));
    for (const auto& p : shown.outerCurve()) curves[1].push_back(toImage(p));
    view_->setEditable(std::move(px), std::move(curves), shown.smooth ? core::PartContours::kCurveSteps : 1);
    smoothBox_->setChecked(shown.smooth);
    // The sample on a base frame (the model's first with a crop, a neutral face) through the edited mask.
    if (head_->hasBaseFace()) {
      const core::MaskPreview shownOn =
          core::previewMask(*head_, part_, core::alphaMask8(alpha_), f.id, head_->firstBaseFrame());
      seam_ = shownOn.seam, region_ = shownOn.region;
      blended_->setImage(toQImage(shownOn.frame(region_)));
    }
    if (coverageToo) {
      coverage_ = features_ ? core::maskCoverage(frames_, alpha_, *features_) : core::MaskCoverage{};
      cutList_->clear();
      for (size_t i = 0; i < coverage_.cutFrames.size() && i < static_cast<size_t>(kCutListMax); ++i) {
        const core::ModelFrame& c = head_->frame(coverage_.cutFrames[i]);
        auto* item = new QListWidgetItem(QString("%1 frame %2").arg(QString::fromStdString(c.sentence)).arg(c.frame));
        item->setData(Qt::UserRole, static_cast<qlonglong>(c.id));
        cutList_->addItem(item);
      }
    }
    figures_->setText(QString("%1%2; seam %3 grey levels a pixel across the soft border")
                          .arg(QString::fromStdString(coverage_.summary(part_)))
                          .arg(painted_ ? " (a painted mask: edit it where it was painted, or fit contours)" : "")
                          .arg(seam_, 0, 'f', 2));
  });
}

bool MaskWindow::apply(const core::PartContours& edited, const QString& what) {
  if (const auto problem = core::contourProblem(edited)) {
    message(QString("%1 refused: %2").arg(what, QString::fromStdString(*problem)), true);
    refresh(contours_, false);  // the drag's picture goes back
    return false;
  }
  steps_.resize(static_cast<size_t>(step_) + 1);
  steps_.push_back(edited);
  ++step_;
  contours_ = edited, painted_ = false;
  refresh(contours_, true);
  message(QString("%1: %2").arg(what, QString::fromStdString(coverage_.summary(part_))));
  return true;
}

std::optional<double> MaskWindow::mirrorAxis() const {
  if (!mirror() || saved_.inner.empty()) return std::nullopt;
  double x = 0;
  for (const auto& p : saved_.inner) x += p.x;
  return x / static_cast<double>(saved_.inner.size());
}

bool MaskWindow::movePoint(core::MaskContour which, int index, glm::dvec2 toMm) {
  return apply(core::movedPoint(contours_, which, static_cast<size_t>(index), toMm, mirrorAxis()), "move a point");
}

bool MaskWindow::setMirror(bool on) {
  mirrorBox_->setChecked(on);
  return true;
}

bool MaskWindow::mirror() const { return mirrorBox_->isChecked(); }

bool MaskWindow::setSmooth(bool on) {
  if (contours_.inner.empty()) {
    smoothBox_->setChecked(false);
    message("no contours to draw (a painted mask): fit contours first", true);
    return false;
  }
  if (contours_.smooth == on) return true;
  core::PartContours edited = contours_;
  edited.smooth = on;
  return apply(edited, on ? "smooth curves" : "polygons");
}

bool MaskWindow::undo() {
  if (!canUndo()) return false;
  contours_ = steps_[static_cast<size_t>(--step_)];
  refresh(contours_, true);
  message("undone");
  return true;
}

bool MaskWindow::redo() {
  if (!canRedo()) return false;
  contours_ = steps_[static_cast<size_t>(++step_)];
  refresh(contours_, true);
  message("redone");
  return true;
}

bool MaskWindow::fitToSamples() {
  return guard([&] {
    if (!db_) throw core::DataError("open a model first");
    if (!features_) throw core::DataError("the model stores no feature points of the " + part_ + " to fit to");
    const core::PartContours fitted =
        core::fitMaskToSamples(frames_, *features_, {}, contours_.inner.empty() ? nullptr : &contours_);
    apply(fitted, "fit to the samples");
  });
}

bool MaskWindow::save() {
  return guard([&] {
    if (!db_) throw core::DataError("open a model first");
    if (painted_ || contours_.inner.empty())
      throw core::DataError("no contours to save (a painted mask stays as it is)");
    const core::EditResult r = db_->setMask(part_, contours_, "the " + part_ + " mask edited in thead-masks");
    saved_ = contours_;
    message(QString("saved: %1 (history %2; the model's undo takes it back)")
                .arg(QString::fromStdString(r.description))
                .arg(r.historyId));
  });
}

bool MaskWindow::undoSaved() {
  return guard([&] {
    if (!db_) throw core::DataError("open a model first");
    const auto r = db_->undo();
    if (!r) throw core::DataError("the model has no edit to undo");
    loadMask();
    refresh(contours_, true);
    message(QString::fromStdString(r->description));
  });
}

bool MaskWindow::playSentence(const QString& text) {
  return guard([&] {
    if (!db_) throw core::DataError("open a model first");
    if (text.trimmed().isEmpty()) throw core::DataError("type a sentence to play");
    playTimer_.stop();
    head_->setMaskAlpha(part_, core::alphaMask8(alpha_));
    core::SynthesisOptions o;
    o.fps = head_->selection().fps > 0 ? head_->selection().fps : 30;
    if (!head_->hasBaseFace()) o.renderer = core::HeadRendererKind::ThreeD;
    plan_ = core::planAnimation(*head_, core::SpeechInput::fromText(text.toStdString()), o);
    renderer_ = core::makeHeadRenderer(*head_, o.renderer);
    played_ = 0, lastPlayed_ = -1;
    playClock_.start();
    playTimer_.start(std::max(1, static_cast<int>(500 / o.fps)));
    message(QString("playing %1 frames through the edited %2 mask (not saved)")
                .arg(plan_->frames.size())
                .arg(QString::fromStdString(part_)));
  });
}

bool MaskWindow::playingSentence() const { return playTimer_.isActive(); }

bool MaskWindow::unsaved() const { return contours_ != saved_; }

bool MaskWindow::checkOutsideChanges() {
  if (!db_ || part_.empty() || !db_->changedElsewhere()) return false;
  const StoredMask stored = storedMask();
  if (stored.painted == painted_ && stored.contours == saved_) return false;
  const QString part = QString::fromStdString(part_);
  if (unsaved()) {
    message(QString("another program changed the %1 mask; your unsaved edit stays (Save replaces it, the other "
                    "stays in the model's history)")
                .arg(part));
    return true;
  }
  loadMask();
  refresh(contours_, true);
  message(QString("another program changed the %1 mask: shown").arg(part));
  return true;
}

void MaskWindow::setCheckerboard(bool on) {
  checkerboard_ = on;
  if (checkerBox_->isChecked() != on) checkerBox_->setChecked(on);
  refresh(contours_, false);
}

void MaskWindow::keyPressEvent(QKeyEvent* e) {
  switch (e->key()) {
    case Qt::Key_Right:
      showSample(sample_ + 1);
      return;
    case Qt::Key_Left:
      showSample(sample_ - 1);
      return;
    default:
      QMainWindow::keyPressEvent(e);
  }
}

void MaskWindow::message(const QString& text, bool error) {
  lastMessage_ = text;
  widgets::tell(this, windowTitle(), text, error);
}

}  // namespace thead::app
