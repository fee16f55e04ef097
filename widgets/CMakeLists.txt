# widgets/: Qt widgets shared by the apps. The only layer besides apps/ that links Qt Widgets.
find_package(Qt6 REQUIRED COMPONENTS Core Gui Widgets)
set(CMAKE_AUTOMOC ON)

thead_gui_library(widgets
  SOURCES src/TimelineView.cpp include/thead/widgets/TimelineView.h src/CurvePlotView.cpp include/thead/widgets/CurvePlotView.h src/FrameView.cpp include/thead/widgets/FrameView.h
          src/WaveformView.cpp include/thead/widgets/WaveformView.h include/thead/widgets/TimeCursor.h
          src/ProgressDialog.cpp include/thead/widgets/ProgressDialog.h src/FrameStrip.cpp include/thead/widgets/FrameStrip.h src/Messages.cpp include/thead/widgets/Messages.h
  PUBLIC_DEPS thead::labels Qt6::Widgets)
