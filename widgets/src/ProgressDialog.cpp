#include "thead/widgets/ProgressDialog.h"

#include <QCoreApplication>
#include <QEventLoop>
#include <QProgressDialog>
#include <QTimer>
#include <atomic>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

namespace thead::widgets {

namespace {

/// The worker's sink: reports are stored, the GUI thread polls them (no signals across threads
/// for every report).
class PolledSink final : public core::ProgressSink {
 public:
  void report(double fraction, std::string_view stage) override {
    std::lock_guard<std::mutex> lock(m_);
    fraction_ = fraction;
    stage_ = std::string(stage);
    ++reports_;
  }
  bool cancelRequested() const override { return cancelled_.load(); }
  void cancel() { cancelled_.store(true); }
  void read(double& f, std::string& stage, int& n) const {
    std::lock_guard<std::mutex> lock(m_);
    f = fraction_, stage = stage_, n = reports_;
  }

 private:
  mutable std::mutex m_;
  double fraction_ = 0;
  std::string stage_;
  int reports_ = 0;
  std::atomic<bool> cancelled_{false};
};

}  // namespace

ProgressOutcome runWithProgress(QWidget* parent, const QString& title,
                                const std::function<void(core::ProgressSink&)>& work, QProgressDialog** dialogOut,
                                int showAfterMs) {
  PolledSink sink;
  QProgressDialog dialog(title, QCoreApplication::translate("thead", "Cancel"), 0, 1000, parent);
  dialog.setWindowTitle(title);
  dialog.setWindowModality(Qt::WindowModal);
  dialog.setMinimumDuration(showAfterMs > 0 ? std::numeric_limits<int>::max() : 0);  // shown by us
  dialog.setAutoClose(false);
  dialog.setAutoReset(false);
  QObject::connect(&dialog, &QProgressDialog::canceled, [&sink] { sink.cancel(); });
  if (dialogOut) *dialogOut = &dialog;

  std::exception_ptr error;
  std::atomic<bool> done{false};
  QEventLoop loop;
  std::thread worker([&] {
    try {
      work(sink);
    } catch (...) {
      error = std::current_exception();
    }
    done.store(true);
    QMetaObject::invokeMethod(&loop, "quit", Qt::QueuedConnection);
  });
  QTimer poll;
  QObject::connect(&poll, &QTimer::timeout, [&] {
    double f;
    std::string stage;
    int n;
    sink.read(f, stage, n);
    if (dialog.wasCanceled()) {
      sink.cancel();
      return;  // setValue would show the cancelled dialog again
    }
    dialog.setValue(static_cast<int>(std::lround(std::clamp(f, 0.0, 1.0) * 1000)));
    if (!stage.empty()) dialog.setLabelText(title + "\n" + QString::fromStdString(stage));
  });
  poll.start(50);
  QTimer later;
  if (showAfterMs > 0) {
    later.setSingleShot(true);
    QObject::connect(&later, &QTimer::timeout, [&] {
      if (!done.load()) dialog.show();
    });
    later.start(showAfterMs);
  } else {
    dialog.show();
  }
  if (!done.load()) loop.exec();
  worker.join();
  poll.stop();
  if (dialog.wasCanceled()) sink.cancel();  // pressed after the last poll, as the work finished
  if (dialogOut) *dialogOut = nullptr;
  ProgressOutcome out;
  double f;
  std::string stage;
  sink.read(f, stage, out.reports);
  out.cancelled = sink.cancelRequested();
  if (error) std::rethrow_exception(error);
  return out;
}

}  // namespace thead::widgets
