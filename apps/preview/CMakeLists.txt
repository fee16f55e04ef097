# thead-preview: the window in a library (the tests drive it), main.cpp on top.
find_package(Qt6 REQUIRED COMPONENTS Widgets Multimedia)
set(CMAKE_AUTOMOC ON)
add_library(thead_preview_window STATIC PreviewWindow.cpp PreviewSearchDock.cpp PreviewCompareDock.cpp PreviewWindow.h
            PreviewFormat.h)
target_include_directories(thead_preview_window PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(thead_preview_window PUBLIC thead::widgets thead::player thead::mesh Qt6::Widgets Qt6::Multimedia)
add_executable(thead-preview main.cpp)
target_link_libraries(thead-preview PRIVATE thead_preview_window)
