# core/synthesis: from a target phoneme timeline to the choice of samples (thesis §3.3): unit
# selection by a Viterbi search over the talent model.
thead_core_library(synthesis
  SOURCES src/UnitSelection.cpp src/SelectionKernels.cpp src/SelectionDatabase.cpp src/AcousticTarget.cpp src/Evaluation.cpp src/AnimationScript.cpp src/PathTable.cpp src/SearchSettings.cpp
  PUBLIC_DEPS thead::base thead::phonetics thead::labels thead::database
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# The search's two hot loops (target cost gather, visual distances) and the acoustic target's
# distances vectorize only when the compiler may reorder float sums.
set_source_files_properties(src/UnitSelection.cpp src/SelectionKernels.cpp src/SelectionDatabase.cpp src/AcousticTarget.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-signed-zeros;-fno-trapping-math")
