#pragma once
// The examiner (thesis §2.5, Fig. 2.16): a recording's video frame, its audio context and its
// phonetic context at one time, to check that audio, phonemes and video line up and to fix
// what does not -- phoneme boundaries and labels (with undo), the audio/video offset from the
// plosives, and the analysis training file (feature points, colour samples).
//
// Times on the views are audio times (the labels' clock); the frame shown at audio time t is
// the one at video time t + the sentence's A/V offset.

#include <QMainWindow>
#include <QUndoStack>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/analysis/PlosiveCheck.h"
#include "thead/analysis/TrainingCheck.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"
#include "thead/media/VideoReader.h"
#include "thead/session/Session.h"
#include "thead/widgets/Messages.h"

class QAudioSink;
class QBuffer;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QTableWidget;

namespace thead::widgets {
class CurvePlotView;
class FrameView;
class TimeCursor;
class TimelineView;
class WaveformView;
}  // namespace thead::widgets

namespace thead::app {

/// A time in milliseconds with one decimal, as the examiner shows offsets and moves.
inline QString ms(core::Seconds s) { return QString::number(1000 * s.count(), 'f', 1); }

/// One recording the examiner shows: from a session, or three files opened alone.
struct ExaminerItem {
  std::string id;
  std::filesystem::path video, audio, labels, analysis;  ///< absolute; audio empty: the video's; analysis may not exist
  std::string transcript;
};

/// What a click on the frame does in the training dock.
enum class TrainingClick { None, SetPoint, SampleSkin, SampleLips, SampleHair };

class ExaminerWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit ExaminerWindow(QWidget* parent = nullptr);
  ~ExaminerWindow() override;

  /// Opens a session folder (throws core::Error with what to fix).
  void openSession(const std::filesystem::path& dir);
  /// Opens one recording: a video, its audio (empty: the video's sound) and its labels.
  void openFiles(const std::filesystem::path& video, const std::filesystem::path& audio,
                 const std::filesystem::path& labels);

  // Navigation. Times are audio times.
  int sentenceCount() const { return static_cast<int>(items_.size()); }
  int sentenceIndex() const { return current_; }
  const ExaminerItem& item() const { return items_.at(current_); }
  /// Shows sentence i (its edits are kept while the window is open). False when out of range.
  bool selectSentence(int index);
  void setTime(core::Seconds t);
  core::Seconds time() const;
  int64_t frame() const { return frame_; }
  int64_t frameCount() const;
  double fps() const;
  void stepFrame(int delta);
  void stepPhone(int delta);
  void stepWord(int delta);

  // Labels.
  const core::LabelTimeline& labels() const;
  /// Moves a boundary (with undo); false with the reason in the status bar when it can't.
  bool moveBoundary(const std::string& tier, core::Seconds from, core::Seconds to);
  bool relabel(const std::string& tier, int index, const std::string& text);
  QUndoStack* undoStack() { return &undo_; }
  /// Unsaved label or training edits.
  bool modified() const;
  /// Writes every edited sentence's labels (its file, and its TextGrid beside when there is
  /// one) and the training file. Errors are reported; returns false then.
  bool save();
  /// Writes the current sentence's labels as a Praat TextGrid.
  void exportTextGrid(const std::filesystem::path& path) const;

  // The A/V offset (§2.5).
  const core::PlosiveCheck& plosives() const { return plosives_; }
  core::Seconds offset() const;
  /// Sets the sentence's own offset (nullopt: the session's) and saves the session.
  void setSentenceOffset(std::optional<core::Seconds> offset);
  /// Measures every sentence and sets the session's offset to the median of all plosives; saves.
  std::optional<core::Seconds> setSessionOffsetFromAll();

  // Audio.
  /// Plays a stretch of the audio (or records that it would, without an output device).
  void play(core::TimeRange range);
  std::optional<core::TimeRange> lastPlayed() const { return lastPlayed_; }

  // Training file (session/analysis-training.json).
  const core::AnalysisTraining& training() const { return training_; }
  /// Marks the current frame (points from the analysis of this frame, or of the first marked frame).
  void markFrame();
  /// Removes the current frame's marks and colour samples (with undo).
  void unmarkFrame();
  void setTrainingClick(TrainingClick mode);
  /// What a click at an image position does in the current mode (with undo).
  void trainingClickAt(QPointF image);
  void selectTrainingPoint(const std::string& name);
  /// Checks the training as it stands (thead analyze --train's check): each marked frame analysed
  /// with the model trained from it, each colour sample against the other classes; the dock lists
  /// the frames and what to fix. False (the reason in the status bar) without a session or marks.
  bool checkTraining();
  const std::optional<core::TrainingCheckReport>& trainingCheck() const { return trainingCheck_; }
  /// Shows frame `frame` of sentence `id`; false when there is no such sentence.
  bool goToFrame(const std::string& id, int64_t frame);

  // The views, for tests and screenshots.
  widgets::TimelineView* timelineView() const { return timeline_; }
  widgets::WaveformView* waveformView() const { return wave_; }
  widgets::FrameView* frameView() const { return frameView_; }
  widgets::CurvePlotView* curveView() const { return curves_; }
  QString lastMessage() const { return lastMessage_; }

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  struct Edited {
    core::LabelTimeline labels;
    bool modified = false;
  };
  void buildUi();
  void buildOffsetDock();    // ExaminerOffsetDock.cpp
  void buildTrainingDock();  // ExaminerTrainingDock.cpp
  void buildActions();
  void loadSentence();
  void showFrame();
  void refreshLabels();
  void refreshPlosives();
  void refreshCurves();
  void refreshTraining();
  void message(const QString& text, bool error = false);
  void setLabels(const std::string& id, const core::LabelTimeline& tl, bool modified);
  /// Puts the current sentence's labels, edited to `after`, on the undo stack (and applies them).
  void pushLabelEdit(const QString& text, const core::LabelTimeline& after);
  void setTraining(const core::AnalysisTraining& tr, bool modified);
  /// Puts the training file, edited to `after`, on the undo stack (and applies it).
  void pushTrainingEdit(const QString& text, const core::AnalysisTraining& after);
  const core::AnalysisTraining::MarkedFrame* markedHere() const;
  /// Runs f; an error is told (status bar, message box) and kept as the last message.
  template <class F>
  bool guard(F&& f) {
    return widgets::guarded(this, windowTitle(), f, &lastMessage_);
  }

  std::optional<core::Session> session_;
  std::vector<ExaminerItem> items_;
  int current_ = -1;
  std::map<std::string, Edited> edited_;
  std::unique_ptr<core::VideoReader> video_;
  core::AudioBuffer audio_;
  std::optional<core::FaceTrack> track_;
  core::PlosiveCheck plosives_;
  int64_t frame_ = 0;
  QUndoStack undo_;
  std::optional<core::TimeRange> lastPlayed_;
  QAudioSink* sink_ = nullptr;
  QBuffer* pcm_ = nullptr;
  std::filesystem::path trainingPath_;
  core::AnalysisTraining training_;
  bool trainingModified_ = false;
  TrainingClick clickMode_ = TrainingClick::None;
  std::string trainingPoint_;
  QString lastMessage_;

  widgets::TimeCursor* cursor_ = nullptr;
  widgets::FrameView* frameView_ = nullptr;
  widgets::WaveformView* wave_ = nullptr;
  widgets::TimelineView* timeline_ = nullptr;
  widgets::CurvePlotView* curves_ = nullptr;
  QListWidget* sentenceList_ = nullptr;
  QTableWidget* plosiveTable_ = nullptr;
  QLabel* plosiveSummary_ = nullptr;
  QDoubleSpinBox* offsetMs_ = nullptr;
  QListWidget* trainingPoints_ = nullptr;
  QComboBox* clickCombo_ = nullptr;
  QLabel* trainingInfo_ = nullptr;
  QListWidget* trainingCheckList_ = nullptr;
  std::optional<core::TrainingCheckReport> trainingCheck_;
  QLabel* position_ = nullptr;
};

}  // namespace thead::app
