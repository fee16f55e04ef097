# The command-line tool. No Qt: it links only core libraries.
thead_embed_text(sample_fig215_cpp kSampleFig215 ${THEAD_RESOURCE_DIR}/samples/fig2-15.phn)

add_executable(thead main.cpp ConsoleProgress.cpp MaskCommand.cpp ConvertCommand.cpp CoverageCommand.cpp
                     PhoneticsCommands.cpp DemoCommand.cpp MediaCommands.cpp SessionCommands.cpp SpeechCommands.cpp AlignCommands.cpp AlignTrainCommand.cpp LabelSessionCommand.cpp TalentCommands.cpp AnalysisCommands.cpp DatabaseCommands.cpp SelectCommand.cpp EvaluateCommand.cpp SynthCommand.cpp ServeCommand.cpp NewscastCommand.cpp SpeakCommand.cpp ClosuresCommand.cpp ScanCommands.cpp ScanPicture.cpp SessionHeadCommand.cpp ${sample_fig215_cpp})
target_link_libraries(thead PRIVATE thead::labels thead::phonetics thead::corpus thead::media thead::session thead::speech thead::talent thead::model thead::render thead::mesh thead::analysis thead::database thead::synthesis thead::player thead::pipeline thead::service thead::samples thead::plot opencv_imgcodecs nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(thead PRIVATE THEAD_VERSION="${PROJECT_VERSION}")
