// Widget tests need one QApplication that lives while the tests run and dies before Qt's
// own statics do.
#include <QApplication>

#include <gtest/gtest.h>

int main(int argc, char** argv) {
  // These widgets need no GL: draw offscreen unless told otherwise (test discovery runs
  // without a display too).
  if (!qEnvironmentVariableIsSet("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
