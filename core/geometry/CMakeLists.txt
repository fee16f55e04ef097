# core/geometry: value types of 3D geometry shared by modelling, analysis and rendering: head
# poses (rotation angles and translation) and pinhole camera intrinsics.
find_package(glm REQUIRED)
thead_core_library(geometry
  SOURCES src/Pose.cpp src/Camera.cpp
  PUBLIC_DEPS thead::base glm::glm
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
