thead_core_library(corpus
  SOURCES src/Coverage.cpp src/CoveragePlot.cpp
  PUBLIC_DEPS thead::base thead::phonetics
  PRIVATE_DEPS thead::plot)
