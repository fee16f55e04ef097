# thead-examiner: the window in a library (the tests drive it), main.cpp on top.
find_package(Qt6 REQUIRED COMPONENTS Widgets Multimedia)
set(CMAKE_AUTOMOC ON)
add_library(thead_examiner_window STATIC ExaminerWindow.cpp ExaminerOffsetDock.cpp ExaminerTrainingDock.cpp ExaminerWindow.h)
target_include_directories(thead_examiner_window PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(thead_examiner_window PUBLIC thead::widgets thead::analysis thead::model thead::labels thead::media thead::session Qt6::Widgets
                                            PRIVATE Qt6::Multimedia)
add_executable(thead-examiner main.cpp)
target_link_libraries(thead-examiner PRIVATE thead_examiner_window)
