#pragma once
// The alpha-mask contour editor (thesis §2.3.3, Eq. 2-1, 2-2, Fig. 2.4): a part's normalized
// sample with the mask's inner and outer contours over it and the alpha they give (a tint or a
// checkerboard), the samples browsed or jumped to where they stress a mask (the widest open
// mouth, the widest smile, the most pursed lips, the lowest jaw, a blink); the contours edited
// with the mouse (ContourView), mirrored across the part's axis, every edit checked (a crossing
// contour is refused with the reason) and undoable; beside them the sample drawn onto a base
// frame through the edited mask with the seam it makes, the samples whose lips the mask cuts,
// the contours fitted to the samples, and Save: one database edit the model's undo takes back.
// The app holds no mask logic: core/database/ModelMasks.h and ModelDatabase do it.

#include <QElapsedTimer>
#include <QMainWindow>
#include <QTimer>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "thead/database/ModelDatabase.h"
#include "thead/database/ModelMasks.h"
#include "thead/player/Synthesize.h"
#include "thead/player/TalkingHead.h"
#include "thead/widgets/Messages.h"

class QCheckBox;
class QComboBox;
class QLabel;
class QListWidget;
class QSlider;

namespace thead::widgets {
class FrameView;
}

namespace thead::app {

class ContourView;

class MaskWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MaskWindow(QWidget* parent = nullptr);
  ~MaskWindow() override;

  /// Opens a model folder (throws core::Error with what to fix) at its mouth mask.
  void openModel(const std::filesystem::path& dir);
  bool hasModel() const { return db_ != nullptr; }
  /// The part edited (mouth, eye-left, eye-right); false, told, for one without a normalized view.
  bool setPart(const std::string& part);
  const std::string& part() const { return part_; }

  /// The sample shown: an index into the model's kept frames (clamped).
  void showSample(int index);
  int sample() const { return sample_; }
  int sampleCount() const { return static_cast<int>(frames_.size()); }
  const core::ModelFrame& sampleFrame() const { return frames_[static_cast<size_t>(sample_)]; }
  /// The first sample of a sentence; false, told, for a sentence the model does not have.
  bool showSentence(const std::string& id);
  /// The next sample (after the one shown, wrapping) whose frame is of the phoneme (its name,
  /// "aa", "m", ...); false, told, for an unknown phoneme or one no kept frame has.
  bool nextOfPhoneme(const std::string& phoneme);
  enum class Extreme { WidestOpen, WidestSmile, MostPursed, LowestJaw, Blink };
  /// Jumps to the sample that stresses the mask most that way (from the stored features).
  bool jumpTo(Extreme e);

  /// The contours being edited (generic head frame, mm) and the edits as the mouse makes them;
  /// each is checked (contourProblem) and refused, told, when it would break the mask.
  const core::PartContours& contours() const { return contours_; }
  bool apply(const core::PartContours& edited, const QString& what);
  bool movePoint(core::MaskContour which, int index, glm::dvec2 toMm);
  bool setMirror(bool on);
  bool mirror() const;
  /// Draws the contours as smooth curves through their points (on) or as polygons: an edit.
  bool setSmooth(bool on);
  bool undo();
  bool redo();
  bool canUndo() const { return step_ > 0; }
  bool canRedo() const { return step_ + 1 < static_cast<int>(steps_.size()); }
  bool fitToSamples();
  /// Saves the contours as the part's mask (a database edit with a history entry).
  bool save();
  /// The model's own undo (thead db undo): takes the last saved edit back and shows that mask.
  bool undoSaved();
  bool unsaved() const;
  /// When another program has committed to the model since the last look and this part's
  /// stored mask is not what this editor saved or loaded: shown if there is no unsaved edit,
  /// else the editor says so and keeps the edit (Save then replaces it; the other stays in the
  /// history). Runs every kOutsideCheckMs; true when the stored mask changed.
  bool checkOutsideChanges();
  static constexpr int kOutsideCheckMs = 2000;

  /// The alpha of the contours (CV_32F, the view's size), the samples whose lips (lids) it cuts, the
  /// seam it makes on the blended frame (grey levels a pixel across the soft border).
  const cv::Mat& alpha() const { return alpha_; }
  const core::MaskCoverage& coverage() const { return coverage_; }
  double seam() const { return seam_; }
  void setCheckerboard(bool on);

  /// Synthesizes a sentence and plays it in the right-hand view, drawn through the edited mask
  /// (TalkingHead::setMaskAlpha: the model on disk unchanged); false, told, when it cannot.
  bool playSentence(const QString& text);
  bool playingSentence() const;
  /// Frames shown by the last playSentence (a late tick skips frames, as a player does).
  int playedFrames() const { return played_; }
  /// The frames of the last sentence played.
  int sentenceFrames() const { return plan_ ? static_cast<int>(plan_->frames.size()) : 0; }

  /// Where a head-frame point (mm, generic frame) shows in the sample view (image pixels) and back.
  QPointF toImage(glm::dvec2 mm) const;
  glm::dvec2 toMm(QPointF image) const;

  QString lastMessage() const { return lastMessage_; }
  ContourView* contourView() const { return view_; }
  widgets::FrameView* blendView() const { return blended_; }
  QListWidget* cutList() const { return cutList_; }

 protected:
  void keyPressEvent(QKeyEvent* event) override;

 private:
  void buildUi();
  void connectEditing();
  /// The part's mask as the model stores it: painted, or its contours (none when painted).
  struct StoredMask {
    bool painted = false;
    core::PartContours contours;
  };
  StoredMask storedMask() const;
  void loadMask();
  /// The mirror's axis: x (mm) of the saved inner contour's centre; none with the mirror off.
  std::optional<double> mirrorAxis() const;
  /// Redraws the sample, contours, alpha and blend for these contours (the current, or a drag's).
  void refresh(const core::PartContours& shown, bool coverageToo);
  void message(const QString& text, bool error = false);
  template <class F>
  bool guard(F&& f) {
    return widgets::guarded(this, windowTitle(), f, &lastMessage_);
  }

  std::filesystem::path modelDir_;
  std::unique_ptr<core::ModelDatabase> db_;
  std::unique_ptr<core::TalkingHead> head_;
  std::vector<core::ModelFrame> frames_;  // the kept frames
  std::string part_;
  const core::ModelPart* view_part_ = nullptr;
  std::optional<core::PartFeatures> features_;  // the part's lips or lids; none for a part without
  int sample_ = 0;
  core::PartContours contours_, saved_;
  std::vector<core::PartContours> steps_;  // the edits, for undo/redo
  int step_ = 0;
  bool painted_ = false, checkerboard_ = false;
  cv::Mat alpha_;
  core::MaskCoverage coverage_;
  double seam_ = NAN;
  cv::Rect region_;  // where the part lands in the frame, with a margin: what the blended view shows
  QString lastMessage_;

  QComboBox* partBox_ = nullptr;
  QComboBox* jumpBox_ = nullptr;
  QComboBox* sentenceBox_ = nullptr;
  QComboBox* phonemeBox_ = nullptr;
  QSlider* slider_ = nullptr;
  QLabel* sampleLabel_ = nullptr;
  QCheckBox* mirrorBox_ = nullptr;
  QCheckBox* smoothBox_ = nullptr;
  QCheckBox* checkerBox_ = nullptr;
  ContourView* view_ = nullptr;
  widgets::FrameView* blended_ = nullptr;
  QLabel* figures_ = nullptr;
  QListWidget* cutList_ = nullptr;
  // The sentence played through the edited mask.
  QTimer playTimer_;
  QTimer outsideTimer_;  // checkOutsideChanges()
  std::optional<core::AnimationPlan> plan_;
  std::unique_ptr<core::HeadRenderer> renderer_;
  int played_ = 0, lastPlayed_ = -1;  // distinct frames shown, the last one
  QElapsedTimer playClock_;
};

}  // namespace thead::app
