# thead-masks: the alpha-mask contour editor; the window in a library (the tests drive it), main.cpp on top.
find_package(Qt6 REQUIRED COMPONENTS Widgets)
set(CMAKE_AUTOMOC ON)
add_library(thead_masks_window STATIC MaskWindow.cpp MaskWindow.h ContourView.cpp ContourView.h)
target_include_directories(thead_masks_window PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(thead_masks_window PUBLIC thead::widgets thead::player thead::database thead::mesh Qt6::Widgets
                      PRIVATE opencv_imgproc)
add_executable(thead-masks main.cpp)
target_link_libraries(thead-masks PRIVATE thead_masks_window)
