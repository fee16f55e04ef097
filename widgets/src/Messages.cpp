#include "thead/widgets/Messages.h"

#include <QMainWindow>
#include <QMessageBox>
#include <QStatusBar>

namespace thead::widgets {

void tell(QMainWindow* window, const QString& title, const QString& text, bool error) {
  window->statusBar()->showMessage(text, error ? 0 : 8000);
  if (!error || !window->isVisible() || qEnvironmentVariableIsSet("THEAD_NO_DIALOGS")) return;
  auto* box = new QMessageBox(QMessageBox::Warning, title, text, QMessageBox::Ok, window);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->setModal(false);
  box->show();
}

QImage imageFromBgr(const unsigned char* data, int width, int height, std::size_t step) {
  if (!data || width <= 0 || height <= 0) return {};
  return QImage(data, width, height, static_cast<qsizetype>(step), QImage::Format_BGR888).copy();
}

}  // namespace thead::widgets
