thead_core_library(labels
  SOURCES src/LabelTimeline.cpp src/LabelFormat.cpp src/TextGrid.cpp src/ThesisPhonemeFile.cpp
          src/AudacityLabels.cpp src/UnitLabelFile.cpp
  PUBLIC_DEPS thead::base)
