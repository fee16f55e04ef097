#pragma once
// thead-scanfit: the head model fitted to a talent's 3D scan (thesis §2.4.7, §4.1.1). Two linked
// 3D views, the scan and the model; the list of the model's landmarks: pick one, click its place
// on the scan (drag it to move it); the automatic proposals shown hollow and accepted in one go;
// the fit run with progress, its residuals as colours on the fitted head with a scale bar in mm
// and each landmark's error in the list; undo for every pick and every fit; the fitted head saved
// as a head model folder (into a session's head/, where analysis and build-db take it). The app
// holds no fitting logic: mesh/ScanFit.h, ScanLandmarks.h and ScanIo.h do it.

#include <QMainWindow>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "SceneView.h"
#include "thead/mesh/ScanFit.h"
#include "thead/mesh/ScanIo.h"
#include "thead/mesh/ScanLandmarks.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QTableWidget;

namespace thead::app {

class ScanFitWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit ScanFitWindow(QWidget* parent = nullptr);
  ~ScanFitWindow() override;

  /// Opens a scan (units nullopt: guessed, told) and proposes its landmarks. Throws core::Error.
  void openScan(const std::filesystem::path& path, std::optional<mesh::LengthUnit> units = std::nullopt);
  bool hasScan() const { return scan_.has_value(); }
  const mesh::ScanReadResult& scan() const { return *scan_; }
  /// The head model fitted (default: the generic head). Throws core::Error.
  void openHead(const std::filesystem::path& dir);

  /// The landmark rows (mesh::scanLandmarkNames()) and the one selected (-1: none).
  const std::vector<std::string>& landmarkNames() const;
  void selectLandmark(int row);
  int selectedLandmark() const { return selected_; }
  /// Where a landmark is placed on the scan (mm), if it is.
  std::optional<glm::dvec3> placed(const std::string& name) const;
  int placedCount() const { return static_cast<int>(state().placed.size()); }
  /// Places (or moves) a landmark: an undoable edit. False, told, without a scan or for an
  /// unknown name.
  bool place(const std::string& name, const glm::dvec3& onScanMm);
  /// Places every proposal not yet placed: one undoable edit.
  bool acceptProposals();
  const std::optional<mesh::LandmarkProposals>& proposals() const { return proposals_; }
  /// Runs the fit (with progress and Cancel): an undoable edit. False, told, when it cannot run
  /// (fewer than 4 placed) or was cancelled.
  bool fit();
  const std::optional<mesh::ScanFitReport>& fitReport() const { return state().fit; }
  bool undo();
  bool redo();
  bool canUndo() const { return step_ > 0; }
  bool canRedo() const { return step_ + 1 < static_cast<int>(steps_.size()); }
  /// Writes the fitted head as a head model folder. False, told, before a fit or on failure.
  bool saveHead(const std::filesystem::path& dir);
  bool saveLandmarks(const std::filesystem::path& file);
  bool openLandmarks(const std::filesystem::path& file);
  /// The last thing told in the status bar.
  QString lastMessage() const { return lastMessage_; }

  SceneView* scanView() const { return scanView_; }
  SceneView* modelView() const { return modelView_; }
  QTableWidget* landmarkTable() const { return table_; }
  QPushButton* fitButton() const { return fitButton_; }
  QPushButton* acceptButton() const { return acceptButton_; }
  QComboBox* styleBox() const { return style_; }

 private:
  struct State {
    std::map<std::string, glm::dvec3> placed;
    std::optional<mesh::ScanFitReport> fit;
  };
  const State& state() const { return steps_[static_cast<size_t>(step_)]; }
  void push(State next, const QString& what);
  void refresh();
  void refreshTable();
  void refreshViews();
  void refreshScaleBar();
  void say(const QString& text, bool error = false);
  void buildMenus();

  std::optional<mesh::ScanReadResult> scan_;
  std::filesystem::path scanPath_;
  SceneView::Layer scanLayer_;  ///< the scan as drawn, made when it is opened
  bool modelFramed_ = false;
  core::HeadModel head_;
  std::filesystem::path headDir_;
  std::optional<mesh::LandmarkProposals> proposals_;
  std::vector<State> steps_{State{}};
  int step_ = 0;
  int selected_ = -1;
  QString lastMessage_;

  SceneView* scanView_ = nullptr;
  SceneView* modelView_ = nullptr;
  QTableWidget* table_ = nullptr;
  QPushButton* fitButton_ = nullptr;
  QPushButton* acceptButton_ = nullptr;
  QComboBox* style_ = nullptr;
  QCheckBox* overlay_ = nullptr;
  QCheckBox* refine_ = nullptr;
  QDoubleSpinBox* scaleMm_ = nullptr;
  QLabel* scaleBar_ = nullptr;
  QLabel* summary_ = nullptr;
};

}  // namespace thead::app
