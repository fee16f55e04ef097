#include "ScanFitWindow.h"

#include <QAction>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QKeySequence>
#include <QLabel>
#include <QMenuBar>
#include <QPainter>
#include <QPushButton>
#include <QSplitter>
#include <QStatusBar>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cmath>

#include <opencv2/imgcodecs.hpp>

#include "SceneView.h"
#include "thead/base/Error.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/render/ColourScale.h"
#include "thead/widgets/Messages.h"
#include "thead/widgets/ProgressDialog.h"

namespace thead::app {
namespace {

const QString kTitle = "thead scan fitter";
constexpr double kDefaultScaleMm = 2.0;

bool isShown(const std::string& part) { return part != core::parts::kTeeth; }

}  // namespace

ScanFitWindow::ScanFitWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("thead scan fitter");
  headDir_ = mesh::genericHeadModelDir();
  head_ = mesh::readHeadModel(headDir_);

  auto* left = new QWidget;
  auto* leftLayout = new QVBoxLayout(left);
  table_ = new QTableWidget(0, 3);
  table_->setHorizontalHeaderLabels({"landmark", "on the scan", "error mm"});
  table_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->setVisible(false);
  connect(table_, &QTableWidget::cellClicked, this, [this](int row, int) { selectLandmark(row); });
  leftLayout->addWidget(new QLabel("Pick a landmark, then click its place on the scan:"));
  leftLayout->addWidget(table_, 1);
  acceptButton_ = new QPushButton("Accept the proposals");
  acceptButton_->setToolTip("place every landmark not yet placed where the automatic proposal puts it");
  connect(acceptButton_, &QPushButton::clicked, this, [this] { acceptProposals(); });
  leftLayout->addWidget(acceptButton_);
  refine_ = new QCheckBox("refine (non-rigid ICP)");
  refine_->setChecked(true);
  refine_->setToolTip("off: the thesis's fit (similarity and cylindrical interpolation) only");
  leftLayout->addWidget(refine_);
  fitButton_ = new QPushButton("Fit");
  fitButton_->setShortcut(QKeySequence("Ctrl+F"));
  connect(fitButton_, &QPushButton::clicked, this, [this] { fit(); });
  leftLayout->addWidget(fitButton_);
  auto* viewRow = new QHBoxLayout;
  style_ = new QComboBox;
  style_->addItems({"shaded", "wireframe", "points"});
  connect(style_, &QComboBox::currentIndexChanged, this, [this](int i) {
    scanView_->setStyle(SceneView::Style(i));
    modelView_->setStyle(SceneView::Style(i));
  });
  viewRow->addWidget(style_);
  overlay_ = new QCheckBox("fit over the scan");
  overlay_->setChecked(true);
  connect(overlay_, &QCheckBox::toggled, this, [this] { refreshViews(); });
  viewRow->addWidget(overlay_);
  leftLayout->addLayout(viewRow);
  auto* scaleRow = new QHBoxLayout;
  scaleRow->addWidget(new QLabel("residual scale"));
  scaleMm_ = new QDoubleSpinBox;
  scaleMm_->setRange(0.1, 50);
  scaleMm_->setValue(kDefaultScaleMm);
  scaleMm_->setSuffix(" mm");
  connect(scaleMm_, &QDoubleSpinBox::valueChanged, this, [this] { refreshViews(); });
  scaleRow->addWidget(scaleMm_);
  leftLayout->addLayout(scaleRow);
  summary_ = new QLabel;
  summary_->setWordWrap(true);
  leftLayout->addWidget(summary_);

  scanView_ = new SceneView;
  modelView_ = new SceneView;
  connect(scanView_, &SceneView::orbited, modelView_, &SceneView::orbitBy);
  connect(modelView_, &SceneView::orbited, scanView_, &SceneView::orbitBy);
  connect(scanView_, &SceneView::picked, this, [this](size_t i) {
    if (selected_ < 0) {
      say("pick a landmark in the list first");
      return;
    }
    const std::string name = landmarkNames()[size_t(selected_)];
    if (place(name, glm::dvec3(scan_->scan.points[i]))) {
      // On to the next landmark not yet placed.
      for (size_t k = 1; k <= landmarkNames().size(); ++k) {
        int row = int((size_t(selected_) + k) % landmarkNames().size());
        if (!placed(landmarkNames()[size_t(row)])) {
          selectLandmark(row);
          break;
        }
      }
    }
  });
  connect(scanView_, &SceneView::markerMoved, this, [this](int marker, size_t i) {
    place(scanView_->markers()[size_t(marker)].name, glm::dvec3(scan_->scan.points[i]));
  });
  auto* modelSide = new QWidget;
  auto* modelLayout = new QVBoxLayout(modelSide);
  modelLayout->setContentsMargins(0, 0, 0, 0);
  modelLayout->addWidget(modelView_, 1);
  scaleBar_ = new QLabel;
  scaleBar_->setFixedHeight(34);
  modelLayout->addWidget(scaleBar_);

  auto* split = new QSplitter;
  split->addWidget(left);
  split->addWidget(scanView_);
  split->addWidget(modelSide);
  split->setStretchFactor(1, 1);
  split->setStretchFactor(2, 1);
  setCentralWidget(split);
  buildMenus();
  resize(1400, 760);
  refresh();
  say("open a scan (PLY, OBJ, OFF, STL, PCD, XYZ, VTK): File > Open scan");
}

ScanFitWindow::~ScanFitWindow() = default;

void ScanFitWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("Open &scan...", QKeySequence::Open, this, [this] {
    const QString f = QFileDialog::getOpenFileName(
        this, "Open a scan", {}, "Scans (*.ply *.obj *.off *.stl *.pcd *.xyz *.asc *.pts *.txt *.csv *.vtk)");
    if (!f.isEmpty())
      widgets::guarded(
          this, kTitle, [&] { openScan(f.toStdString()); }, &lastMessage_);
  });
  file->addAction("Open &head model...", this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Head model folder to fit");
    if (!d.isEmpty())
      widgets::guarded(
          this, kTitle, [&] { openHead(d.toStdString()); }, &lastMessage_);
  });
  file->addAction("Open &landmarks...", this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Landmark file", {}, "Landmarks (*.json *.csv)");
    if (!f.isEmpty()) openLandmarks(f.toStdString());
  });
  file->addAction("Save l&andmarks...", this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Landmark file", "landmarks.json", "Landmarks (*.json *.csv)");
    if (!f.isEmpty()) saveLandmarks(f.toStdString());
  });
  file->addAction("&Save fitted head...", QKeySequence::Save, this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Folder for the fitted head (a session's head/)");
    if (!d.isEmpty()) saveHead(d.toStdString());
  });
  QMenu* edit = menuBar()->addMenu("&Edit");
  edit->addAction("&Undo", QKeySequence::Undo, this, [this] { undo(); });
  edit->addAction("&Redo", QKeySequence::Redo, this, [this] { redo(); });
}

const std::vector<std::string>& ScanFitWindow::landmarkNames() const { return mesh::scanLandmarkNames(); }

void ScanFitWindow::say(const QString& text, bool error) {
  lastMessage_ = text;
  widgets::tell(this, kTitle, text, error);
}

void ScanFitWindow::openScan(const std::filesystem::path& path, std::optional<mesh::LengthUnit> units) {
  mesh::ScanReadOptions o;
  o.units = units;
  mesh::ScanReadResult r;
  std::exception_ptr failure;
  widgets::runWithProgress(
      this, "Reading the scan",
      [&](core::ProgressSink& sink) {
        try {
          r = mesh::readScan(path, o, &sink);
        } catch (...) {
          failure = std::current_exception();
        }
      },
      nullptr, 300);
  if (failure) std::rethrow_exception(failure);
  scan_ = std::move(r);
  scanPath_ = path;
  // The scan's picture, made once (its mesh, normals and texture do not change with the edits).
  scanLayer_ = SceneView::Layer{};
  const auto& sc = scan_->scan;
  scanLayer_.mesh.positions = sc.points;
  scanLayer_.mesh.texcoords =
      sc.texcoords.empty() ? std::vector<glm::vec2>(sc.points.size(), glm::vec2(0.5f)) : sc.texcoords;
  for (const auto& t : sc.triangles) scanLayer_.mesh.triangles.push_back({t[0], t[1], t[2]});
  scanLayer_.mesh.computeNormals();
  if (!sc.texture.empty()) scanLayer_.texture = cv::imread(sc.texture.string(), cv::IMREAD_COLOR);
  if (scanLayer_.texture.empty()) scanLayer_.texture = cv::Mat(4, 4, CV_8UC3, cv::Scalar(165, 180, 205));
  steps_ = {State{}};
  step_ = 0;
  proposals_.reset();
  QString note;
  widgets::runWithProgress(
      this, "Proposing the landmarks",
      [&](core::ProgressSink& sink) {
        try {
          proposals_ = mesh::proposeLandmarks(scan_->scan, head_, {}, &sink);
        } catch (const core::Error& e) {
          note = QString::fromUtf8(e.what());
        }
      },
      nullptr, 300);
  auto [lo, hi] = scan_->scan.bounds();
  const glm::dvec3 centre =
      proposals_ ? proposals_->alignment.apply(glm::dvec3(0, -20, 0)) : glm::dvec3((lo + hi) * 0.5f);
  const double radius = 0.5 * glm::length(glm::dvec3(hi - lo));
  // On the face when one was found (a face is about 230 mm from chin to crown), else the scan.
  scanView_->frame(centre, proposals_ ? 115.0 * proposals_->alignment.scale : std::min(radius, 160.0),
                   proposals_ ? glm::transpose(proposals_->alignment.rotation) : glm::dmat3(1.0));
  scanView_->setPickPoints(&scan_->scan.points);
  if (!scan_->scan.isMesh()) style_->setCurrentIndex(int(SceneView::Style::Points));
  selectLandmark(0);
  refresh();
  say(QString::fromStdString(path.filename().string() + ": " + scan_->format + ", " +
                             std::to_string(scan_->scan.points.size()) + " points; " + scan_->unitsReason) +
      (proposals_ ? QString("; landmarks proposed (hollow): accept them, or place each") : "; " + note));
}

void ScanFitWindow::openHead(const std::filesystem::path& dir) {
  head_ = mesh::readHeadModel(dir);
  headDir_ = dir;
  steps_ = {State{state().placed, std::nullopt}};
  step_ = 0;
  refresh();
  say(QString::fromStdString("head model " + head_.name + " from " + dir.string()));
}

void ScanFitWindow::selectLandmark(int row) {
  selected_ = row >= 0 && row < int(landmarkNames().size()) ? row : -1;
  table_->selectRow(selected_);
  refreshViews();
}

std::optional<glm::dvec3> ScanFitWindow::placed(const std::string& name) const {
  auto it = state().placed.find(name);
  if (it == state().placed.end()) return std::nullopt;
  return it->second;
}

void ScanFitWindow::push(State next, const QString& what) {
  steps_.resize(size_t(step_) + 1);
  steps_.push_back(std::move(next));
  ++step_;
  refresh();
  say(what);
}

bool ScanFitWindow::place(const std::string& name, const glm::dvec3& at) {
  if (!scan_) {
    say("open a scan first", true);
    return false;
  }
  if (std::find(landmarkNames().begin(), landmarkNames().end(), name) == landmarkNames().end()) {
    say(QString::fromStdString("no landmark \"" + name + "\""), true);
    return false;
  }
  State next{state().placed, state().fit};
  const bool moved = next.placed.count(name) > 0;
  next.placed[name] = at;
  push(std::move(next), QString::fromStdString((moved ? "moved " : "placed ") + name));
  return true;
}

bool ScanFitWindow::acceptProposals() {
  if (!proposals_) {
    say("no proposals for this scan: place the landmarks by hand", true);
    return false;
  }
  State next{state().placed, state().fit};
  int added = 0;
  for (const auto& p : proposals_->pairs)
    if (!next.placed.count(p.name)) next.placed[p.name] = p.scan, ++added;
  if (added == 0) {
    say("every landmark is placed already");
    return false;
  }
  push(std::move(next), QString("placed %1 landmarks where the proposals put them").arg(added));
  return true;
}

bool ScanFitWindow::fit() {
  if (!scan_) {
    say("open a scan first", true);
    return false;
  }
  std::vector<mesh::LandmarkPair> pairs;
  for (const auto& n : landmarkNames())
    if (auto p = placed(n)) pairs.push_back({n, *p});
  if (pairs.size() < 4) {
    say(QString("the fit needs at least 4 landmarks placed (%1 are)").arg(pairs.size()), true);
    return false;
  }
  mesh::ScanFitOptions o;
  o.refine = refine_->isChecked();
  std::optional<mesh::ScanFitReport> report;
  std::exception_ptr failure;
  fitButton_->setEnabled(false);
  const auto outcome = widgets::runWithProgress(
      this, "Fitting the head to the scan",
      [&](core::ProgressSink& sink) {
        try {
          report = mesh::fitHeadToScan(head_, scan_->scan, pairs, o, &sink);
        } catch (...) {
          failure = std::current_exception();
        }
      },
      nullptr, 200);
  fitButton_->setEnabled(true);
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const std::exception& e) {
      say(QString::fromUtf8(e.what()), true);
    }
    return false;
  }
  if (outcome.cancelled || !report || report->cancelled) {
    say("fit cancelled; nothing changed");
    return false;
  }
  report->head.name = scanPath_.stem().string();
  const auto& d = report->distance;
  QString what = QString("fitted: the scan is %1 mm from the head on average over the face (median %2, 95% %3)")
                     .arg(d.mean, 0, 'f', 2)
                     .arg(d.median, 0, 'f', 2)
                     .arg(d.p95, 0, 'f', 2);
  for (const auto& w : report->warnings) what += "; " + QString::fromStdString(w);
  push(State{state().placed, std::move(report)}, what);
  return true;
}

bool ScanFitWindow::undo() {
  if (!canUndo()) return false;
  --step_;
  refresh();
  say("undone");
  return true;
}

bool ScanFitWindow::redo() {
  if (!canRedo()) return false;
  ++step_;
  refresh();
  say("redone");
  return true;
}

bool ScanFitWindow::saveHead(const std::filesystem::path& dir) {
  if (!fitReport()) {
    say("fit the head first", true);
    return false;
  }
  return widgets::guarded(
      this, kTitle,
      [&] {
        if (auto p = fitReport()->head.problem()) throw core::DataError("the fitted head is not valid: " + *p);
        mesh::writeHeadModel(fitReport()->head, dir);
        say(QString::fromStdString("fitted head written to " + dir.string()));
      },
      &lastMessage_);
}

bool ScanFitWindow::saveLandmarks(const std::filesystem::path& file) {
  return widgets::guarded(
      this, kTitle,
      [&] {
        std::vector<mesh::LandmarkPair> pairs;
        for (const auto& [n, p] : state().placed) pairs.push_back({n, p});
        mesh::writeLandmarkPairs(pairs, file);
        say(QString::fromStdString(std::to_string(pairs.size()) + " landmarks written to " + file.string()));
      },
      &lastMessage_);
}

bool ScanFitWindow::openLandmarks(const std::filesystem::path& file) {
  if (!scan_) {
    say("open a scan first", true);
    return false;
  }
  return widgets::guarded(
      this, kTitle,
      [&] {
        const auto pairs = mesh::readLandmarkPairs(file, scan_->units);
        State next{state().placed, state().fit};
        for (const auto& p : pairs) {
          if (std::find(landmarkNames().begin(), landmarkNames().end(), p.name) == landmarkNames().end())
            throw core::DataError("\"" + p.name + "\" is not a landmark the fit pairs",
                                  core::ErrorContext::inFile(file));
          next.placed[p.name] = p.scan;
        }
        push(std::move(next),
             QString::fromStdString(std::to_string(pairs.size()) + " landmarks from " + file.string()));
      },
      &lastMessage_);
}

void ScanFitWindow::refresh() {
  refreshTable();
  refreshViews();
  acceptButton_->setEnabled(proposals_.has_value());
  fitButton_->setEnabled(scan_.has_value());
  if (const auto& f = fitReport()) {
    summary_->setText(QString("Fit: face distance mean %1, median %2, 95% %3 mm over %4 scan points; scale %5")
                          .arg(f->distance.mean, 0, 'f', 2)
                          .arg(f->distance.median, 0, 'f', 2)
                          .arg(f->distance.p95, 0, 'f', 2)
                          .arg(f->distance.points)
                          .arg(f->similarity.scale, 0, 'f', 3));
  } else {
    summary_->setText(
        QString("%1 of %2 landmarks placed; at least 4 to fit").arg(placedCount()).arg(landmarkNames().size()));
  }
}

void ScanFitWindow::refreshTable() {
  const auto& names = landmarkNames();
  table_->setRowCount(int(names.size()));
  std::map<std::string, double> error;
  if (const auto& f = fitReport())
    for (const auto& l : f->landmarks) error[l.name] = l.fittedMm;
  for (int r = 0; r < int(names.size()); ++r) {
    const auto& n = names[size_t(r)];
    auto p = placed(n);
    auto set = [&](int c, const QString& t) {
      auto* item = table_->item(r, c);
      if (!item) table_->setItem(r, c, item = new QTableWidgetItem);
      item->setText(t);
    };
    set(0, QString::fromStdString(n));
    set(1, p ? QString("%1, %2, %3").arg(p->x, 0, 'f', 1).arg(p->y, 0, 'f', 1).arg(p->z, 0, 'f', 1) : QString("-"));
    set(2, error.count(n) ? QString::number(error[n], 'f', 2) : QString());
  }
  if (selected_ >= 0) table_->selectRow(selected_);
}

void ScanFitWindow::refreshScaleBar() {
  QPixmap bar(std::max(scaleBar_->width(), 200), scaleBar_->height());
  bar.fill(QColor(48, 44, 40));
  QPainter p(&bar);
  const int x0 = 10, x1 = bar.width() - 90, y = 4, h = 12;
  for (int x = x0; x < x1; ++x) {
    cv::Vec3b c = core::colourScaleBgr(double(x - x0) / (x1 - x0));
    p.setPen(QColor(c[2], c[1], c[0]));
    p.drawLine(x, y, x, y + h);
  }
  p.setPen(QColor(230, 230, 230));
  for (int k = 0; k <= 4; ++k)
    p.drawText(x0 + (x1 - x0) * k / 4 - 8, y + h + 14, QString::number(scaleMm_->value() * k / 4, 'f', 1));
  p.drawText(x1 + 8, y + h + 2, "mm to scan");
  scaleBar_->setPixmap(bar);
}

void ScanFitWindow::refreshViews() {
  const auto& fitted = fitReport();
  const core::HeadModel& shown = fitted ? fitted->head : head_;
  const double scale = scaleMm_->value();
  // The model (or the fitted head, coloured by its distance to the scan).
  std::vector<SceneView::Layer> model;
  const cv::Mat grey(4, 4, CV_8UC3, cv::Scalar(175, 185, 200));
  for (const auto& part : shown.parts) {
    if (!isShown(part.name)) continue;
    SceneView::Layer l;
    l.mesh = core::RenderMesh::fromPart(part);
    l.texture = grey;
    if (fitted) {
      auto it = fitted->vertexResidualMm.find(part.name);
      if (it != fitted->vertexResidualMm.end() && it->second.size() == l.mesh.positions.size()) {
        for (size_t i = 0; i < it->second.size(); ++i) {
          const float d = it->second[i];
          l.mesh.texcoords[i] = core::colourScaleTexcoord(d, scale);
        }
        l.texture = core::colourScaleTexture();
        l.lit = false;
      }
    }
    model.push_back(std::move(l));
  }
  modelView_->setLayers(std::move(model));
  if (!modelFramed_) modelView_->frame(glm::dvec3(0, -20, 0), 130), modelFramed_ = true;
  std::vector<SceneView::Marker> modelMarks;
  for (int r = 0; r < int(landmarkNames().size()); ++r) {
    const auto& n = landmarkNames()[size_t(r)];
    glm::dvec3 p = mesh::fitPointPosition(shown, n);
    modelMarks.push_back({n, p, placed(n) ? QColor(255, 190, 60) : QColor(140, 140, 140), false, r == selected_});
  }
  modelView_->setMarkers(std::move(modelMarks));
  refreshScaleBar();
  if (!scan_) return;
  // The scan, and the fitted head over it (half transparent), in the scan's frame.
  std::vector<SceneView::Layer> layers;
  layers.push_back(scanLayer_);
  if (fitted && overlay_->isChecked())
    for (const auto& part : fitted->head.parts) {
      if (!isShown(part.name) || !fitted->vertexResidualMm.count(part.name)) continue;
      SceneView::Layer l;
      l.mesh = core::RenderMesh::fromPart(part);
      const auto& res = fitted->vertexResidualMm.at(part.name);
      for (size_t i = 0; i < l.mesh.positions.size(); ++i) {
        l.mesh.positions[i] =
            glm::vec3(fitted->similarity.rotation * glm::dvec3(l.mesh.positions[i]) + fitted->similarity.translation);
        const float d = i < res.size() ? res[i] : -1.0f;
        l.mesh.texcoords[i] = core::colourScaleTexcoord(d, scale);
      }
      l.mesh.computeNormals();
      l.texture = core::colourScaleTexture(true, 110);
      l.blend = true;
      l.lit = false;
      layers.push_back(std::move(l));
    }
  scanView_->setLayers(std::move(layers));
  std::vector<SceneView::Marker> marks;
  for (int r = 0; r < int(landmarkNames().size()); ++r) {
    const auto& n = landmarkNames()[size_t(r)];
    if (auto p = placed(n)) {
      marks.push_back({n, *p, QColor(255, 190, 60), false, r == selected_});
    } else if (proposals_) {
      for (const auto& q : proposals_->pairs)
        if (q.name == n) marks.push_back({n, q.scan, QColor(90, 220, 255), true, r == selected_});
    }
  }
  scanView_->setMarkers(std::move(marks));
}

}  // namespace thead::app
