thead_core_library(plot
  SOURCES src/Chart.cpp
  PUBLIC_DEPS thead::base opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
target_include_directories(thead_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
