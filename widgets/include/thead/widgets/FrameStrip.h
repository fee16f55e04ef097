#pragma once
// A row of small frames with captions (e.g. the mouth samples around a closure), some marked
// (e.g. those inside the labelled segment) and one current; a click picks a frame.

#include <QImage>
#include <QString>
#include <QWidget>
#include <vector>

namespace thead::widgets {

struct StripFrame {
  QImage image;
  QString caption;      ///< under the frame (e.g. its time and phoneme)
  bool marked = false;  ///< drawn with a coloured frame
};

class FrameStrip : public QWidget {
  Q_OBJECT
 public:
  explicit FrameStrip(QWidget* parent = nullptr);
  void setFrames(std::vector<StripFrame> frames);
  const std::vector<StripFrame>& frames() const { return frames_; }
  void setCurrent(int index);
  int current() const { return current_; }
  /// The widget rectangle of frame i (all frames share one height; width by aspect ratio).
  QRect frameRect(int index) const;
  QSize sizeHint() const override;
  /// As tall as the frames need at this width (their aspect ratio kept).
  bool hasHeightForWidth() const override { return true; }
  int heightForWidth(int width) const override;

  static constexpr int kCaption = 16;
  static constexpr int kGap = 4;

 signals:
  void frameClicked(int index);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;

 private:
  std::vector<StripFrame> frames_;
  int current_ = -1;
  int cellWidth() const;
};

}  // namespace thead::widgets
