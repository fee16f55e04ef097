# core/analysis: per-frame face measurements (pose, mouth, feature points) and their CSV, shared
# by image analysis and by the virtual talent's ground truth so the two compare directly; head
# pose from feature points (POSIT).
find_package(Eigen3 REQUIRED NO_MODULE)
thead_core_library(analysis
  SOURCES src/FaceTrack.cpp src/Posit.cpp src/PoseStudy.cpp src/FaceAnalysis.cpp src/LipOpening.cpp src/TrainingCheck.cpp src/FaceSources.cpp src/AnalysisImage.cpp src/ColourClasses.cpp src/FaceModelTraining.cpp src/TrackFilter.cpp src/ShapeFilter.cpp src/SessionAnalysis.cpp src/PlosiveCheck.cpp src/FeatureBundle.cpp include/thead/analysis/PlosiveCheck.h
  PUBLIC_DEPS thead::base thead::geometry thead::session thead::media thead::labels opencv_core
  PRIVATE_DEPS Eigen3::Eigen thead::plot opencv_calib3d opencv_imgproc opencv_objdetect nlohmann_json::nlohmann_json)
