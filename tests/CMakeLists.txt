# Tests, one executable per module. Tests that read ../shared/data skip with a message when
# it is absent. Widget tests run with QT_QPA_PLATFORM=offscreen (no GL needed yet).
set(THEAD_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)

add_library(thead_testsupport STATIC support/TestSupport.cpp)
target_include_directories(thead_testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(thead_testsupport PUBLIC thead::base GTest::gtest)
target_compile_definitions(thead_testsupport PUBLIC
  THEAD_SHARED_DATA_DIR="${THEAD_SHARED_DATA_DIR}"
  THEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  THEAD_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_library(thead_testmain STATIC support/TestMain.cpp)
target_link_libraries(thead_testmain PUBLIC thead::base GTest::gtest)

function(thead_test name)
  cmake_parse_arguments(ARG "OWN_MAIN" "" "SOURCES;LIBS;ENV" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE thead_testsupport ${ARG_LIBS} GTest::gmock)
  if(NOT ARG_OWN_MAIN)
    target_link_libraries(${name} PRIVATE thead_testmain)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${ARG_ENV}")
endfunction()

thead_test(base_tests SOURCES base/TextTest.cpp base/ErrorTest.cpp LIBS thead::base)
thead_test(labels_tests
  SOURCES labels/TextGridTest.cpp labels/ThesisFileTest.cpp labels/LineFormatsTest.cpp
          labels/RealDataTest.cpp labels/PraatTest.cpp labels/LabelEditTest.cpp
  LIBS thead::labels)
thead_test(phonetics_tests
  SOURCES phonetics/PhonemeTest.cpp phonetics/PhoneSetTest.cpp phonetics/VisemeTest.cpp
          phonetics/LexiconTest.cpp phonetics/SyllabifierTest.cpp
  LIBS thead::phonetics)
thead_test(corpus_tests SOURCES corpus/CoverageTest.cpp plot/ChartTest.cpp
  LIBS thead::corpus thead::plot opencv_imgcodecs)
thead_test(media_tests
  SOURCES media/MediaTestFiles.cpp media/VideoReaderTest.cpp media/AudioTest.cpp media/VideoWriterTest.cpp
          media/BrowserPlaybackTest.cpp media/ImageFilesTest.cpp
  LIBS thead::media opencv_imgproc)
thead_test(session_tests SOURCES session/SessionTest.cpp media/MediaTestFiles.cpp LIBS thead::session thead::media)
thead_test(speech_tests SOURCES speech/TtsTest.cpp speech/AlignTest.cpp speech/BoundaryModelTest.cpp LIBS thead::speech)
thead_test(mesh_tests SOURCES mesh/MeshIoTest.cpp mesh/ScanIoTest.cpp mesh/ScanFitTest.cpp model/HeadModelTest.cpp LIBS thead::mesh thead::model thead::geometry)
thead_test(analysis_tests SOURCES analysis/PositTest.cpp analysis/FeatureBundleTest.cpp analysis/WhiteBalanceTest.cpp analysis/ShapeFilterTest.cpp analysis/LipFixtureTest.cpp
  analysis/TrainingCheckTest.cpp analysis/MouthLayoutTest.cpp analysis/LipEdgeTest.cpp analysis/LongVideoTest.cpp
  LIBS thead::analysis thead::model thead::session thead::database thead::mesh)
thead_test(render_tests SOURCES render/RendererTest.cpp LIBS thead::render)
thead_test(talent_tests SOURCES talent/TalentTest.cpp talent/AnalysisOnTalentTest.cpp LIBS thead::talent thead::media thead::speech thead::labels opencv_imgproc)
thead_test(database_tests SOURCES database/DatabaseTest.cpp database/GridModelTest.cpp database/ScaleFixtureTest.cpp database/DerivedUpdateTest.cpp database/UpgradeTest.cpp
  LIBS thead::database thead::synthesis thead::samples thead::talent thead::pipeline thead::model thead::media thead::analysis thead::phonetics thead::speech
       thead::labels thead::session nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc PkgConfig::SQLITE3)
thead_test(synthesis_tests SOURCES synthesis/UnitSelectionTest.cpp synthesis/SearchSettingsTest.cpp
  LIBS thead::synthesis thead::database thead::talent thead::pipeline thead::model thead::labels)
thead_test(player_tests SOURCES player/PlayerTest.cpp player/BaseMinutesTest.cpp player/LowerFaceTest.cpp player/GrainTest.cpp player/ComparisonTest.cpp player/MaskEditTest.cpp
  player/BlindStripsTest.cpp player/RecordedSceneTest.cpp player/OpenCacheTest.cpp
  LIBS PkgConfig::SQLITE3 thead::player thead::talent thead::pipeline thead::analysis thead::database thead::model thead::media thead::labels opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
thead_test(service_tests SOURCES service/ServiceTest.cpp service/NewscastTest.cpp
  LIBS thead::service thead::pipeline thead::talent thead::model Boost::headers nlohmann_json::nlohmann_json)
add_dependencies(service_tests thead)
target_compile_definitions(service_tests PRIVATE THEAD_CLI="$<TARGET_FILE:thead>")
thead_test(cli_tests SOURCES cli/CliTest.cpp cli/ScanCliTest.cpp LIBS thead::labels thead::media opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(cli_tests thead)
# The fuzz targets (tests/fuzz) replayed on their seeds and past findings; scripts/fuzz.sh fuzzes them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
file(GLOB THEAD_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
thead_test(fuzz_replay_tests SOURCES fuzz/ReplayTest.cpp ${THEAD_FUZZ_SOURCES}
  LIBS thead::labels thead::speech thead::phonetics thead::session thead::geometry thead::model thead::mesh
       thead::synthesis thead::analysis thead::player thead::service thead::media thead::database PkgConfig::SQLITE3)
target_compile_definitions(fuzz_replay_tests PRIVATE THEAD_FUZZ_REPLAY THEAD_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz"
  THEAD_FUZZ_GENERIC_HEAD="${THEAD_RESOURCE_DIR}/model/generic")
target_compile_definitions(cli_tests PRIVATE THEAD_CLI="$<TARGET_FILE:thead>")

if(THEAD_BUILD_GUI)
  find_package(Qt6 REQUIRED COMPONENTS Test)
  thead_test(widgets_tests OWN_MAIN SOURCES widgets/main.cpp widgets/TimelineViewTest.cpp widgets/CurvePlotViewTest.cpp widgets/FrameViewTest.cpp widgets/EditingWidgetsTest.cpp LIBS thead::widgets Qt6::Test
             ENV "QT_QPA_PLATFORM=offscreen")
endif()

# The scan fitter, driven the same way: scanfit_synthetic (always), scanfit_cyberware (skips
# without ../shared/data), scanfit_bad_file.
if(THEAD_BUILD_GUI)
  set(CMAKE_AUTOMOC ON)
  add_executable(scanfit_tests apps/ScanFitTest.cpp)
  target_compile_definitions(scanfit_tests PRIVATE THEAD_CLI="$<TARGET_FILE:thead>")
  target_include_directories(scanfit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/apps)
  target_link_libraries(scanfit_tests PRIVATE thead_testsupport thead_scanfit_window thead::mesh thead::talent thead::pipeline thead::session
                                              thead::speech thead::analysis thead::database thead::labels Qt6::Test)
  add_dependencies(scanfit_tests thead)
  foreach(which synthetic cyberware)
    add_test(NAME scanfit_${which} COMMAND scanfit_tests ${which})
    set_tests_properties(scanfit_${which} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP   :" TIMEOUT 600)
  endforeach()
  add_test(NAME scanfit_bad_file COMMAND thead-scanfit ${CMAKE_CURRENT_BINARY_DIR}/no-such-scan.ply)
  set_tests_properties(scanfit_bad_file PROPERTIES ENVIRONMENT "THEAD_NO_DIALOGS=1" PASS_REGULAR_EXPRESSION "scan file not found" TIMEOUT 60)
endif()

# The apps, driven through QtTest under the virtual X server: CTest names examiner_talent,
# examiner_grid, closures_talent, closures_grid, preview_talent, preview_grid, masks_talent,
# masks_grid (the GRID ones skip without ../shared/data).
if(THEAD_BUILD_GUI)
  set(CMAKE_AUTOMOC ON)
  foreach(app examiner closures preview masks)
    if(app STREQUAL "examiner")
      set(source apps/ExaminerTest.cpp)
    elseif(app STREQUAL "preview")
      set(source apps/PreviewTest.cpp)
    elseif(app STREQUAL "masks")
      set(source apps/MaskTest.cpp)
    else()
      set(source apps/ClosuresTest.cpp)
    endif()
    add_executable(${app}_tests ${source})
    target_compile_definitions(${app}_tests PRIVATE THEAD_CLI="$<TARGET_FILE:thead>")
    target_include_directories(${app}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/apps)
    target_link_libraries(${app}_tests PRIVATE thead_testsupport thead_${app}_window thead::talent thead::pipeline thead::session thead::speech
                                               thead::analysis thead::database thead::model thead::labels Qt6::Test)
    # The program itself: a folder that is not a session/model is one clear line and exit 1.
    add_test(NAME ${app}_bad_folder COMMAND thead-${app} ${CMAKE_CURRENT_BINARY_DIR}/no-such-folder)
    set_tests_properties(${app}_bad_folder PROPERTIES ENVIRONMENT "THEAD_NO_DIALOGS=1" PASS_REGULAR_EXPRESSION "not a (session|model) folder" TIMEOUT 60)
    foreach(which talent grid)
      add_test(NAME ${app}_${which} COMMAND ${app}_tests ${which})
      # COST: start the GRID ones early, so that building their fixture overlaps the other tests.
      set_tests_properties(${app}_${which} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP   :" TIMEOUT 900 COST 300)
    endforeach()
  endforeach()
endif()
