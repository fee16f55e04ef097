# core/talent: the virtual talent -- coarticulated mouth, head motion, blinks and gaze, painted
# and rendered from the generic head model, with exact ground truth; and recording it as a
# session (the test data of every later stage, and the README's built-in default).
thead_embed_text(demo_sentences_cpp kDemoSentences ${THEAD_RESOURCE_DIR}/corpus/demo-sentences.txt)
thead_core_library(talent
  SOURCES src/Coarticulation.cpp src/TalentMotion.cpp src/VirtualTalent.cpp src/RecordTalent.cpp src/TalentTraining.cpp ${demo_sentences_cpp}
  PUBLIC_DEPS thead::base thead::geometry thead::model thead::render thead::analysis thead::labels thead::phonetics
              thead::session opencv_core
  PRIVATE_DEPS thead::speech thead::media opencv_imgproc nlohmann_json::nlohmann_json)
