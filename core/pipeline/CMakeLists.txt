# core/pipeline: the workflows that chain the subsystems -- a recording session to a talent
# model (record or import, label, train, analyse, build) in one facade, for the CLI's demo, the
# benchmarks and the tests alike; and the synthesis rendered and analysed back (the final-video check).
thead_core_library(pipeline
  SOURCES src/TalentModel.cpp src/FinalVideoCheck.cpp src/BlindStrips.cpp
  PUBLIC_DEPS thead::base thead::model thead::session thead::speech thead::analysis thead::talent thead::database thead::player)
