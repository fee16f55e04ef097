#pragma once
// The closure corrector (thesis §4.1.2, §4.2): every bilabial closure (m, b, p) of a model's
// labels with the confidence that the recorded lips are closed during it, the least confident
// first; for the one selected, the mouth samples around it, the lip-opening curve with the
// phone boundaries, and the correction suggested from the visual channel. The technician
// accepts it, rejects it (kept in MODEL/closure-review.json), or drags the boundaries; accepts
// every suggestion above a confidence at once. Every change to the labels is a database
// transaction with its history entry: Undo and Redo are the database's.

#include <QMainWindow>
#include <QTimer>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "thead/database/ClosureReview.h"
#include "thead/database/ModelDatabase.h"
#include "thead/widgets/Messages.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QTableWidget;

namespace thead::widgets {
class CurvePlotView;
class FrameStrip;
class TimelineView;
}  // namespace thead::widgets

namespace thead::app {

using core::ClosureKey;

class ClosureWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit ClosureWindow(QWidget* parent = nullptr);

  /// Opens a model folder (throws core::Error with what to fix).
  void openModel(const std::filesystem::path& dir);

  /// All closures, least confident first (unmeasured last).
  const std::vector<core::ClosureReview>& closures() const { return all_; }
  /// Those the filters let through, in the table's order.
  const std::vector<core::ClosureReview>& shown() const { return shown_; }
  /// Filters: a phoneme name ("" all, "m", "b", "p"), a sentence id substring, closed ones hidden.
  void setFilter(const std::string& phoneme, const std::string& sentence, bool hideClosed);
  /// Selects row i of the table; false when out of range.
  bool select(int row);
  std::optional<core::ClosureReview> selected() const;

  /// Applies the selected closure's suggestion (one transaction). False when it has none.
  bool acceptSuggestion();
  /// Marks the selected closure as checked and left as it is (or clears the mark).
  void toggleRejected();
  bool rejected(const ClosureKey& key) const { return rejected_.count(key) > 0; }
  /// Applies every suggestion reaching `confidence` (of closures below it) as one transaction;
  /// returns how many closures moved.
  int acceptAllAbove(double confidence);
  /// Moves the boundary of the selected closure's sentence at `from` to `to` (a drag).
  bool moveBoundary(core::Seconds from, core::Seconds to);
  bool undo();
  bool redo();
  /// Closures still to check: measured, not closed, not rejected.
  int left() const;
  /// When another program (thead db, the mask editor, a second corrector) has committed an edit
  /// to the model since the last look: the list is reviewed again and the status bar says so.
  /// Runs every kOutsideCheckMs while a model is open; true when it reloaded.
  bool checkOutsideChanges();
  static constexpr int kOutsideCheckMs = 2000;

  core::ModelDatabase& database() { return *db_; }
  widgets::TimelineView* timelineView() const { return timeline_; }
  widgets::FrameStrip* strip() const { return strip_; }
  widgets::CurvePlotView* curveView() const { return curve_; }
  QString lastMessage() const { return lastMessage_; }
  /// The time window shown around the selected closure.
  core::TimeRange window() const { return window_; }

 private:
  void buildUi();
  void review(const std::string& sentence = {});
  void refreshTable();
  void showSelected();
  void saveRejections() const;
  bool step(bool back);  // undo (back) or redo
  void message(const QString& text, bool error = false);
  /// Runs f; an error is told (status bar, message box) and kept as the last message.
  template <class F>
  bool guard(F&& f) {
    return widgets::guarded(this, windowTitle(), f, &lastMessage_);
  }

  std::optional<core::ModelDatabase> db_;
  QTimer outsideTimer_;  // checkOutsideChanges()
  core::ClosureReviewOptions options_;
  std::vector<core::ClosureReview> all_, shown_;
  std::set<ClosureKey> rejected_;
  std::string phonemeFilter_, sentenceFilter_;
  bool hideClosed_ = false;
  std::optional<ClosureKey> current_;
  core::TimeRange window_;
  QString lastMessage_;

  QTableWidget* table_ = nullptr;
  QLabel* counter_ = nullptr;
  QLabel* detail_ = nullptr;
  QComboBox* phonemeBox_ = nullptr;
  QLineEdit* sentenceBox_ = nullptr;
  QCheckBox* hideClosedBox_ = nullptr;
  QDoubleSpinBox* batchConfidence_ = nullptr;
  widgets::FrameStrip* strip_ = nullptr;
  widgets::CurvePlotView* curve_ = nullptr;
  widgets::TimelineView* timeline_ = nullptr;
};

}  // namespace thead::app
