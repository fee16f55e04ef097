#pragma once
// The synthesis preview (thesis §3.1, §3.3): type a sentence (markup allowed, errors marked as
// you type), Ctrl+Enter synthesizes it, and the window plays it with its sound at the model's
// frame rate -- play/pause (Space), scrub, step a frame (Left/Right), loop -- beside why it looks
// as it does: the segments of the search's best path (Fig. 3.7) with the recorded sentence and
// frames each came from and its costs, and the chosen samples' mouth opening against the target
// trajectory with the phone boundaries (Fig. 3.15). One cursor for every view. The app holds no
// synthesis logic: planPreview (core/player/Preview.h) does it all.

#include <QElapsedTimer>
#include <QMainWindow>
#include <QTimer>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "thead/player/Preview.h"
#include "thead/player/TalkingHead.h"
#include "thead/synthesis/SearchSettings.h"
#include "thead/widgets/Messages.h"

class QAbstractSpinBox;
class QAudioSink;
class QBuffer;
class QCheckBox;
class QComboBox;
class QLabel;
class QPlainTextEdit;
class QPushButton;
class QSlider;
class QSpinBox;
class QTableWidget;

namespace thead::widgets {
class CurvePlotView;
class FrameStrip;
class FrameView;
class TimeCursor;
}  // namespace thead::widgets

namespace thead::app {

class PreviewWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit PreviewWindow(QWidget* parent = nullptr);
  ~PreviewWindow() override;

  /// Opens a model folder (throws core::Error with what to fix); the last opened are remembered.
  /// Behind a progress bar with Cancel when it takes a while (a cancel keeps the model shown);
  /// false when cancelled.
  bool openModel(const std::filesystem::path& dir);
  /// When another program (the closure corrector, the mask editor, thead db) has committed an
  /// edit to the open model: the status bar says so and File > Reopen (F5) synthesizes with it.
  /// Runs every kOutsideCheckMs; true when it told.
  bool checkOutsideChanges();
  static constexpr int kOutsideCheckMs = 2000;
  /// Whether a long job (opening, synthesizing, exporting) is under way: a second one is refused.
  bool busy() const { return busy_; }
  /// Milliseconds a job runs before its progress bar shows (default 300; tests set 0 to cancel).
  void setProgressDelay(int ms) { progressDelayMs_ = ms; }
  bool hasModel() const { return head_ != nullptr; }

  /// The text to say, and the markup problem in it ("" when it parses).
  void setText(const QString& text);
  QString markupProblem() const { return markupProblem_; }
  /// Synthesizes the text (Ctrl+Enter); false, with the reason told, when it cannot or was
  /// cancelled (a long text plans behind a progress bar with Cancel; nothing on screen changes).
  bool synthesize();
  const core::PreviewResult* result() const { return result_ ? &*result_ : nullptr; }

  /// The frame under the cursor (-1: none) and moving it (clamped); rendered when shown.
  int currentFrame() const { return current_; }
  void showFrame(int frame);
  /// Plays from the cursor to the end (or, after playSelection, to the end of the selection).
  void play();
  /// Plays the segments selected in the path table (Shift+Space), from the first one's first
  /// frame to the last one's last frame; looping, if on, within them. False when none is selected.
  bool playSelection();
  void pause();
  bool playing() const { return timer_.isActive(); }
  /// The output frames play() plays: the whole sentence, or the selection being played.
  std::pair<int, int> playRange() const { return {rangeFirst_, rangeLast_}; }
  void setLoop(bool loop);
  /// Frames the playback skipped because a tick came late (shown in the status line).
  int droppedFrames() const { return dropped_; }
  /// Seconds from the last synthesize() call to its first frame on screen.
  double firstFrameSeconds() const { return firstFrameSeconds_; }

  /// Writes the sentence on screen as out: .mp4 (H.264 + AAC), else a folder of PNG frames with
  /// speech.wav; script, if given, gets the animation script (JSON). The same options as the
  /// preview, so the video is the one previewed. Behind a progress bar with Cancel.
  bool exportVideo(const std::filesystem::path& out);
  /// Writes the animation script of the sentence on screen (what `thead synth --script` writes).
  bool exportScript(const std::filesystem::path& file);

  /// The search settings the next synthesis uses (the Search dock's controls), each change
  /// re-synthesizing the sentence shown; Reset puts the defaults back.
  const core::SearchSettings& settings() const { return settings_; }
  /// Sets one setting by its key (as a control would); false for an unknown key.
  bool setSetting(const std::string& key, double value);
  void resetSettings();
  void saveSettings(const std::filesystem::path& file) const;
  void loadSettings(const std::filesystem::path& file);

  /// A/B: keep the result shown as A; then each flip shows the other one (picture, curve, path,
  /// costs). showingA() tells which is on screen.
  bool keepAsA();
  bool flipAB();
  bool showingA() const { return showingA_; }
  bool hasA() const { return a_ != nullptr; }

  /// Against the truth: a recorded sentence of the model synthesized from its own labels with
  /// itself left out, beside the recording (the leave-one-out of `thead evaluate --sentence ID`,
  /// with the current search settings); false, with the reason told, for an unknown sentence.
  bool compareWith(const std::string& sentence);
  const core::RecordingComparison* comparison() const { return comparison_ ? &*comparison_ : nullptr; }
  /// The compared frame shown (both pictures), clamped.
  void showComparedFrame(int frame);
  int comparedFrame() const { return comparedFrame_; }
  /// Plays the comparison (both pictures in step) with the recording's sound where the model's
  /// session still has it; pauses the sentence's playback. False when there is no comparison.
  bool playComparison();
  void pauseComparison();
  bool comparisonPlaying() const { return compareTimer_.isActive(); }
  /// Writes the comparison side by side as an MP4 (writeComparisonVideo), behind a progress bar
  /// with Cancel.
  bool exportComparison(const std::filesystem::path& out);

  QString lastMessage() const { return lastMessage_; }
  widgets::FrameView* frameView() const { return view_; }
  widgets::CurvePlotView* curveView() const { return curve_; }
  QTableWidget* pathTable() const { return path_; }
  /// The chosen mouth samples around the cursor (the current one marked); a click moves to it.
  widgets::FrameStrip* mouthStrip() const { return strip_; }
  /// The recorded frame a segment of the path came from (a click on the segment shows it).
  void showSource(int segment);
  widgets::FrameView* sourceView() const { return sourceView_; }
  QPlainTextEdit* textBox() const { return text_; }

 protected:
  void keyPressEvent(QKeyEvent* event) override;
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  /// Marks the window busy for a scope (a job's progress bar up or about to be).
  struct BusyScope {
    bool& busy;
    explicit BusyScope(bool& b) : busy(b) { busy = true; }
    ~BusyScope() { busy = false; }
  };
  /// Throws DataError (told by guard) while a job is under way: one at a time.
  void requireIdle() const;
  void buildUi();
  void buildSearchDock();
  void buildCompareDock();
  void syncSettingControls();
  void checkMarkup();
  core::SynthesisOptions options() const;
  void showResult();
  void showStrip();
  void tick();
  void compareTick();
  void startPlayback(double fromSeconds, QTimer& timer, double fps, const core::AudioBuffer& sound);
  void startAudio(const core::AudioBuffer& sound, double fromSeconds);
  void stopAudio();
  double clockSeconds() const;
  void message(const QString& text, bool error = false);
  template <class F>
  bool guard(F&& f) {
    return widgets::guarded(this, windowTitle(), f, &lastMessage_);
  }

  std::filesystem::path modelDir_;
  std::string synthesizedText_;  // the text of the result on screen (B)
  std::unique_ptr<core::TalkingHead> head_;
  std::unique_ptr<core::HeadRenderer> renderer_;
  std::optional<core::PreviewResult> result_;
  std::vector<QImage> frames_;  // rendered so far (null: not yet)
  core::SearchSettings settings_;
  /// A result kept for A/B, with its pictures, renderer and settings.
  struct Kept {
    std::optional<core::PreviewResult> result;
    std::vector<QImage> frames;
    std::unique_ptr<core::HeadRenderer> renderer;
    core::SearchSettings settings;
  };
  std::unique_ptr<Kept> a_;
  bool showingA_ = false;
  QTimer resynth_;     // a setting changed: synthesize again once the controls rest
  QTimer stripLater_;  // the strip follows the cursor once the picture is on screen
  std::vector<QAbstractSpinBox*> settingControls_;
  QLabel* abLabel_ = nullptr;
  // Against a recording.
  std::optional<core::RecordingComparison> comparison_;
  std::unique_ptr<core::HeadRenderer> compareRenderer_;
  int comparedFrame_ = -1;
  QComboBox* compareSentence_ = nullptr;
  QLabel* compareFigures_ = nullptr;
  QSlider* compareSlider_ = nullptr;
  QPushButton* comparePlay_ = nullptr;
  QLabel* compareSound_ = nullptr;
  QTimer compareTimer_;
  widgets::FrameView* recordedView_ = nullptr;
  widgets::FrameView* synthesizedView_ = nullptr;
  widgets::CurvePlotView* compareCurve_ = nullptr;
  bool busy_ = false;
  int progressDelayMs_ = 300;
  int current_ = -1;
  int rangeFirst_ = 0, rangeLast_ = -1;  // what play() plays (-1: to the end)
  bool loop_ = false;
  int dropped_ = 0;
  double firstFrameSeconds_ = 0;
  QString markupProblem_, lastMessage_;

  // Playback: the clock is the sound's position where a device plays it, else a timer.
  QTimer timer_;
  QTimer outsideTimer_;  // checkOutsideChanges()
  QElapsedTimer clock_;
  double clockStart_ = 0;  // seconds at clock_'s start
  QByteArray pcm_;
  QBuffer* pcmDevice_ = nullptr;
  QAudioSink* sink_ = nullptr;

  QPlainTextEdit* text_ = nullptr;
  QLabel* markupLabel_ = nullptr;
  QComboBox* voice_ = nullptr;
  QComboBox* rendererBox_ = nullptr;
  QSpinBox* seed_ = nullptr;
  QCheckBox* headMotion_ = nullptr;
  QCheckBox* blinks_ = nullptr;
  widgets::FrameStrip* strip_ = nullptr;
  widgets::FrameView* sourceView_ = nullptr;
  QLabel* sourceCaption_ = nullptr;
  std::unique_ptr<core::HeadRenderer> sourceRenderer_;
  QPushButton* sayButton_ = nullptr;
  QPushButton* playButton_ = nullptr;
  QCheckBox* loopBox_ = nullptr;
  QSlider* slider_ = nullptr;
  QLabel* frameLabel_ = nullptr;
  QLabel* sourceLabel_ = nullptr;
  widgets::FrameView* view_ = nullptr;
  widgets::CurvePlotView* curve_ = nullptr;
  widgets::TimeCursor* cursor_ = nullptr;
  QTableWidget* path_ = nullptr;
};

}  // namespace thead::app
