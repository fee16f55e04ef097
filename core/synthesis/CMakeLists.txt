# core/synthesis: from a target phoneme timeline to the choice of samples (thesis §3.3): unit
# selection by a Viterbi search over the talent model.
thead_core_library(synthesis
  SOURCES src/UnitSelection.cpp src/Evaluation.cpp
  PUBLIC_DEPS thead::base thead::phonetics thead::labels thead::database)
