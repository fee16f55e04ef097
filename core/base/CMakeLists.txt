thead_core_library(base
  SOURCES src/Error.cpp src/CacheDir.cpp src/Text.cpp src/Progress.cpp src/Random.cpp src/Parallel.cpp src/Statistics.cpp
  PUBLIC_DEPS Threads::Threads)
