# mesh/: geometry behind the project's own interfaces. OpenMesh and PCL are linked PRIVATE and
# their headers are included only in src/ (PCL in one translation unit, as its headers are slow).
find_package(OpenMesh REQUIRED)
set(CMAKE_DISABLE_FIND_PACKAGE_VTK ON)
find_package(PCL 1.12 REQUIRED COMPONENTS common io)
find_package(glm REQUIRED)

thead_mesh_library(mesh
  SOURCES src/MeshIo.cpp src/PointCloudIo.cpp src/TriangleMesh.cpp src/HeadModelIo.cpp
  PUBLIC_DEPS thead::base thead::model glm::glm
  PRIVATE_DEPS OpenMeshCore nlohmann_json::nlohmann_json ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES})
target_include_directories(thead_mesh SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(thead_mesh PRIVATE ${PCL_DEFINITIONS} _USE_MATH_DEFINES)
target_compile_definitions(thead_mesh PRIVATE THEAD_RESOURCE_DIR="${THEAD_RESOURCE_DIR}")
