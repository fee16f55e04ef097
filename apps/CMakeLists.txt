add_subdirectory(thead)
