# thead-closures: the window in a library (the tests drive it), main.cpp on top.
find_package(Qt6 REQUIRED COMPONENTS Widgets)
set(CMAKE_AUTOMOC ON)
add_library(thead_closures_window STATIC ClosureWindow.cpp ClosureWindow.h)
target_include_directories(thead_closures_window PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(thead_closures_window PUBLIC thead::widgets thead::database Qt6::Widgets PRIVATE nlohmann_json::nlohmann_json)
add_executable(thead-closures main.cpp)
target_link_libraries(thead-closures PRIVATE thead_closures_window)
