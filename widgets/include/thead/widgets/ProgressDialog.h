#pragma once
// Long core work behind a progress dialog with Cancel: runWithProgress() runs a workflow on a
// worker thread, giving it a core::ProgressSink whose reports move the dialog's bar and whose
// cancelRequested() turns true when the user presses Cancel. The GUI stays live meanwhile; an
// exception thrown by the work is rethrown in the caller's thread.

#include <QString>
#include <functional>

#include "thead/base/Progress.h"

class QWidget;
class QProgressDialog;

namespace thead::widgets {

struct ProgressOutcome {
  bool cancelled = false;  ///< the user pressed Cancel (the work may have finished first: the caller drops it)
  int reports = 0;         ///< progress reports received
};

/// Runs work(sink) on a worker thread behind a modal progress dialog titled `title` and
/// returns when it has finished. If `dialogOut` is given, it points at the dialog while it is
/// shown (tests press Cancel through it). showAfterMs > 0: the dialog appears only if the work
/// is still going after that long (quick work shows nothing; the caller keeps its own window
/// from taking a second job meanwhile).
ProgressOutcome runWithProgress(QWidget* parent, const QString& title,
                                const std::function<void(core::ProgressSink&)>& work,
                                QProgressDialog** dialogOut = nullptr, int showAfterMs = 0);

}  // namespace thead::widgets
