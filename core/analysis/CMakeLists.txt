# core/analysis: per-frame face measurements (pose, mouth, feature points) and their CSV, shared
# by image analysis and by the virtual talent's ground truth so the two compare directly.
thead_core_library(analysis
  SOURCES src/FaceTrack.cpp
  PUBLIC_DEPS thead::base thead::geometry)
