# core/database: the talent model folder (thesis §2.6.4-2.6.5, §3.3.4-3.3.6, §3.5.2, §4.1.1): the
# SQLite catalog of frames, samples, labels and derived tables, the memory-mapped sample
# archives, the build from an analysed session, and the scrubbing edits with undo/redo.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
thead_core_library(database
  SOURCES src/Sqlite.cpp src/Catalog.cpp src/VisualStats.cpp src/ClosureReview.cpp src/ModelDatabase.cpp src/ModelMasks.cpp src/BuildModel.cpp src/BuildPlan.cpp src/BuildExtract.cpp src/BuildCatalog.cpp src/ScaleFixture.cpp src/SampleBlocks.cpp src/FrameBlocks.cpp src/UpgradeModel.cpp
  PUBLIC_DEPS thead::base thead::geometry thead::model thead::phonetics thead::media thead::samples thead::session opencv_core
  PRIVATE_DEPS PkgConfig::SQLITE3 thead::analysis thead::labels thead::speech nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
