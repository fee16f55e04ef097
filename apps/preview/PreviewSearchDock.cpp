// The preview's Search settings dock: every setting of the search as a control, Reset, the
// settings file, and A/B (Keep as A, Flip).
#include <QCheckBox>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QScrollArea>
#include <QSlider>
#include <QSpinBox>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "PreviewFormat.h"
#include "PreviewWindow.h"
#include "thead/base/Error.h"
#include "thead/widgets/CurvePlotView.h"
#include "thead/widgets/FrameView.h"

namespace thead::app {

namespace fs = std::filesystem;

void PreviewWindow::buildSearchDock() {
  auto* dock = new QDockWidget("Search settings", this);
  dock->setObjectName("search");
  auto* body = new QWidget;
  auto* v = new QVBoxLayout(body);
  auto* form = new QFormLayout;
  for (const core::SearchSetting& p : core::searchSettings()) {
    const QString label = QString::fromStdString(p.label + (p.unit.empty() ? "" : " (" + p.unit + ")"));
    const QString tip = QString::fromStdString(p.help) + QString(" -- default %1").arg(p.defaultValue());
    QAbstractSpinBox* box = nullptr;
    const std::string key = p.key;
    if (p.integer) {
      auto* b = new QSpinBox;
      b->setRange(static_cast<int>(p.min), static_cast<int>(p.max));
      connect(b, &QSpinBox::valueChanged, this, [this, key](int x) { setSetting(key, x); });
      box = b;
    } else {
      auto* b = new QDoubleSpinBox;
      b->setDecimals(p.max <= 1 ? 4 : 3);
      b->setRange(p.min, p.max);
      b->setSingleStep(std::max(1e-3, 0.1 * std::max(std::abs(p.defaultValue()), 1e-2)));
      connect(b, &QDoubleSpinBox::valueChanged, this, [this, key](double x) { setSetting(key, x); });
      box = b;
    }
    box->setObjectName(QString::fromStdString("setting_" + p.key));
    box->setToolTip(tip);
    box->setKeyboardTracking(false);
    auto* l = new QLabel(label);
    l->setToolTip(tip);
    form->addRow(l, box);
    settingControls_.push_back(box);
  }
  v->addLayout(form);
  auto* buttons = new QHBoxLayout;
  auto* reset = new QPushButton("Reset");
  reset->setToolTip("every setting back to its default");
  connect(reset, &QPushButton::clicked, this, [this] { resetSettings(); });
  auto* keep = new QPushButton("Keep as A");
  keep->setToolTip("keep the result shown as A; change settings, synthesize, then flip (B) between the two");
  connect(keep, &QPushButton::clicked, this, [this] { keepAsA(); });
  auto* flip = new QPushButton("Flip A/B (B)");
  connect(flip, &QPushButton::clicked, this, [this] { flipAB(); });
  buttons->addWidget(reset);
  buttons->addWidget(keep);
  buttons->addWidget(flip);
  v->addLayout(buttons);
  abLabel_ = new QLabel("A/B: nothing kept");
  v->addWidget(abLabel_);
  v->addStretch(1);
  auto* scroll = new QScrollArea;
  scroll->setWidget(body);
  scroll->setWidgetResizable(true);
  dock->setWidget(scroll);
  body->setMinimumWidth(body->sizeHint().width());
  scroll->setMinimumWidth(body->sizeHint().width() + 24);
  addDockWidget(Qt::RightDockWidgetArea, dock);
  syncSettingControls();
}

void PreviewWindow::syncSettingControls() {
  const auto& all = core::searchSettings();
  for (size_t i = 0; i < all.size(); ++i) {
    QAbstractSpinBox* box = settingControls_[i];
    const QSignalBlocker quiet(box);
    if (auto* b = qobject_cast<QSpinBox*>(box))
      b->setValue(static_cast<int>(std::lround(all[i].get(settings_))));
    else if (auto* d = qobject_cast<QDoubleSpinBox*>(box))
      d->setValue(all[i].get(settings_));
  }
}

bool PreviewWindow::setSetting(const std::string& key, double value) {
  const core::SearchSetting* p = core::findSearchSetting(key);
  if (!p) return false;
  p->set(settings_, std::clamp(value, p->min, p->max));
  syncSettingControls();
  if (result_) resynth_.start();
  return true;
}

void PreviewWindow::resetSettings() {
  settings_ = core::SearchSettings{};
  syncSettingControls();
  if (result_) resynth_.start();
  message("search settings: the defaults");
}

void PreviewWindow::saveSettings(const fs::path& file) const {
  core::writeSearchSettings(file, settings_);
  const_cast<PreviewWindow*>(this)->message(
      QString("search settings saved to %1 (thead synth --settings FILE reads it)")
          .arg(QString::fromStdString(file.string())));
}

void PreviewWindow::loadSettings(const fs::path& file) {
  core::SearchSettings s = settings_;
  core::readSearchSettings(file, s);  // throws with the file and the setting; nothing changed then
  settings_ = s;
  syncSettingControls();
  if (result_) resynth_.start();
  message(QString("search settings read from %1").arg(QString::fromStdString(file.string())));
}

bool PreviewWindow::keepAsA() {
  if (!result_) {
    message("synthesize something to keep first", true);
    return false;
  }
  if (showingA_) flipAB();  // keep what is B
  a_ = std::make_unique<Kept>();
  a_->result = result_;
  a_->frames = frames_;
  a_->renderer = core::makeHeadRenderer(*head_, renderer_->kind());
  a_->settings = settings_;
  abLabel_->setText("A/B: A kept; change settings, then flip (B) to compare");
  message("kept as A");
  return true;
}

bool PreviewWindow::flipAB() {
  if (!a_ || !a_->result) {
    message("nothing kept as A yet (Keep as A)", true);
    return false;
  }
  pause();
  const int at = current_;
  std::swap(result_, a_->result);
  std::swap(frames_, a_->frames);
  std::swap(renderer_, a_->renderer);
  std::swap(settings_, a_->settings);
  showingA_ = !showingA_;
  syncSettingControls();
  showResult();
  current_ = -1;
  showFrame(at);
  abLabel_->setText(showingA_ ? "A/B: showing A (the kept result)" : "A/B: showing B (the latest)");
  message(QString("showing %1: %2").arg(showingA_ ? "A" : "B").arg(QString::fromStdString(result_->summary())));
  return true;
}

}  // namespace thead::app
