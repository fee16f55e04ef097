# mesh/: geometry behind the project's own interfaces. OpenMesh and PCL are linked PRIVATE and
# their headers are included only in src/ (PCL in one translation unit, as its headers are slow).
find_package(OpenMesh REQUIRED)
set(CMAKE_DISABLE_FIND_PACKAGE_VTK ON)
find_package(PCL 1.12 REQUIRED COMPONENTS common kdtree)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(glm REQUIRED)

thead_mesh_library(mesh
  SOURCES src/MeshIo.cpp src/PointCloudIo.cpp src/TriangleMesh.cpp src/HeadModelIo.cpp
    src/scan/ScanIo.cpp src/scan/PlyReader.cpp src/scan/PolygonFormats.cpp src/scan/PointFormats.cpp src/scan/VtkReader.cpp
    src/fit/FitGeometry.cpp src/fit/NearestPoints.cpp src/fit/Similarity.cpp src/fit/CylindricalWarp.cpp
    src/fit/NonRigidIcp.cpp src/fit/SurfaceDistance.cpp src/fit/ScanFit.cpp src/fit/SyntheticScan.cpp
    src/fit/ScanLandmarks.cpp src/fit/LandmarkProposals.cpp
  PUBLIC_DEPS thead::base thead::model glm::glm
  PRIVATE_DEPS OpenMeshCore nlohmann_json::nlohmann_json ${PCL_COMMON_LIBRARIES} ${PCL_KDTREE_LIBRARIES} Eigen3::Eigen)
target_include_directories(thead_mesh SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(thead_mesh PRIVATE ${PCL_DEFINITIONS} _USE_MATH_DEFINES)
target_compile_definitions(thead_mesh PRIVATE THEAD_RESOURCE_DIR="${THEAD_RESOURCE_DIR}")
