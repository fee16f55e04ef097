# thead-scanfit: the head model fitted to a talent's 3D scan; the window in a library (the tests
# drive it), main.cpp on top.
find_package(Qt6 REQUIRED COMPONENTS Widgets)
set(CMAKE_AUTOMOC ON)
add_library(thead_scanfit_window STATIC ScanFitWindow.cpp ScanFitWindow.h SceneView.cpp SceneView.h)
target_include_directories(thead_scanfit_window PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(thead_scanfit_window PUBLIC thead::widgets thead::render thead::mesh Qt6::Widgets
                      PRIVATE opencv_imgcodecs)
add_executable(thead-scanfit main.cpp)
target_link_libraries(thead-scanfit PRIVATE thead_scanfit_window)
