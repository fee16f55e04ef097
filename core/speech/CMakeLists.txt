# core/speech: text-to-speech through Flite's C API (phone timings, syllables, stress, ToBI
# events), and the text markup of pauses and expressions. Flite ships no pkg-config or CMake
# file: link its libraries by name.
find_path(FLITE_INCLUDE_DIR flite/flite.h REQUIRED)
find_library(FLITE_LIB flite REQUIRED)
set(flite_libs)
foreach(lib flite_cmu_us_kal16 flite_cmu_us_slt flite_cmu_us_rms flite_cmu_us_awb flite_usenglish flite_cmulex)
  find_library(${lib}_path ${lib} REQUIRED)
  list(APPEND flite_libs ${${lib}_path})
endforeach()

find_package(PkgConfig REQUIRED)
# Debian's pocketsphinx.pc names include folders that do not exist: keep those that do.
pkg_check_modules(POCKETSPHINX REQUIRED pocketsphinx)
set(pocketsphinx_includes)
foreach(dir ${POCKETSPHINX_INCLUDE_DIRS})
  if(EXISTS ${dir})
    list(APPEND pocketsphinx_includes ${dir})
  endif()
endforeach()

thead_embed_text(boundary_model_cpp kBuiltinBoundaryModel ${THEAD_RESOURCE_DIR}/speech/boundary-model.txt)
thead_embed_text(synthetic_boundary_model_cpp kBuiltinSyntheticBoundaryModel ${THEAD_RESOURCE_DIR}/speech/boundary-model-synthetic.txt)
thead_embed_text(boundary_sentences_cpp kBoundaryTrainingSentences ${THEAD_RESOURCE_DIR}/corpus/boundary-training.txt)

thead_core_library(speech
  SOURCES ${boundary_model_cpp} ${synthetic_boundary_model_cpp} ${boundary_sentences_cpp} src/BoundaryModel.cpp src/BoundaryCorpus.cpp src/Markup.cpp src/Tts.cpp src/Aligner.cpp src/AlignmentEvaluation.cpp src/BoundaryRefiner.cpp src/LetterToSound.cpp src/LabelSession.cpp src/FrameAcoustics.cpp
  PUBLIC_DEPS thead::base thead::labels thead::phonetics thead::media thead::session opencv_core
  PRIVATE_DEPS ${POCKETSPHINX_LIBRARIES} ${flite_libs} ${FLITE_LIB} m)
target_include_directories(thead_speech SYSTEM PRIVATE ${FLITE_INCLUDE_DIR} ${pocketsphinx_includes})
