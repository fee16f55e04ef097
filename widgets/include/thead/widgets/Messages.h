#pragma once
// How the apps tell the user: a line in the main window's status bar and, for an error, a
// non-modal message box as well (none when THEAD_NO_DIALOGS is set, as in the tests). Every user
// action of a window runs through guarded(), so a failed action says what is wrong and leaves
// the data as it was.

#include <QImage>
#include <QString>
#include <cstddef>
#include <exception>

class QMainWindow;

namespace thead::widgets {

/// Shows `text` in the window's status bar (an error stays until replaced) and, for an error
/// while the window is visible, in a message box titled `title`.
void tell(QMainWindow* window, const QString& title, const QString& text, bool error);

/// Runs f(); an exception's message is told as an error and kept in *last (when given).
/// Returns whether f finished.
template <class F>
bool guarded(QMainWindow* window, const QString& title, F&& f, QString* last = nullptr) {
  try {
    f();
    return true;
  } catch (const std::exception& e) {
    const QString text = QString::fromUtf8(e.what());
    if (last) *last = text;
    tell(window, title, text, true);
    return false;
  }
}

/// A copy of an 8-bit BGR picture (OpenCV's layout: rows of width * 3 bytes, `step` apart).
QImage imageFromBgr(const unsigned char* data, int width, int height, std::size_t step);

}  // namespace thead::widgets
