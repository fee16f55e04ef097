thead_core_library(labels
  SOURCES src/LabelTimeline.cpp src/LabelFormat.cpp src/TextGrid.cpp src/ThesisPhonemeFile.cpp
          src/AudacityLabels.cpp src/UnitLabelFile.cpp src/LabelEdit.cpp include/thead/labels/LabelEdit.h
  PUBLIC_DEPS thead::base)
