# core/analysis: per-frame face measurements (pose, mouth, feature points) and their CSV, shared
# by image analysis and by the virtual talent's ground truth so the two compare directly; head
# pose from feature points (POSIT).
find_package(Eigen3 REQUIRED NO_MODULE)
thead_core_library(analysis
  SOURCES src/FaceTrack.cpp src/Posit.cpp src/PoseStudy.cpp src/FaceAnalysis.cpp src/SessionAnalysis.cpp
  PUBLIC_DEPS thead::base thead::geometry thead::session opencv_core
  PRIVATE_DEPS thead::media Eigen3::Eigen thead::plot opencv_calib3d opencv_imgproc nlohmann_json::nlohmann_json)
