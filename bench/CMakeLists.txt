# Benchmarks (Google Benchmark). Run: build/bin/thead_bench [--benchmark_filter=...]
add_executable(thead_bench LabelsBench.cpp CoverageBench.cpp)
target_link_libraries(thead_bench PRIVATE thead::labels thead::phonetics thead::corpus thead::speech benchmark::benchmark_main)

add_executable(media_bench MediaBench.cpp)
target_link_libraries(media_bench PRIVATE thead::media benchmark::benchmark)
target_compile_definitions(media_bench PRIVATE THEAD_SHARED_DATA_DIR="${THEAD_SHARED_DATA_DIR}")

add_executable(speech_bench SpeechBench.cpp)
target_link_libraries(speech_bench PRIVATE thead::speech benchmark::benchmark)

add_executable(talent_bench TalentBench.cpp)
target_link_libraries(talent_bench PRIVATE thead::talent thead::model benchmark::benchmark)

add_executable(database_bench DatabaseBench.cpp)
target_link_libraries(database_bench PRIVATE thead::database thead::samples thead::talent thead::pipeline thead::model benchmark::benchmark)

add_executable(synthesis_bench SynthesisBench.cpp)
target_link_libraries(synthesis_bench PRIVATE thead::synthesis thead::database benchmark::benchmark)

add_executable(player_bench PlayerBench.cpp)
target_link_libraries(player_bench PRIVATE thead::player thead::talent thead::pipeline thead::database thead::model thead::mesh benchmark::benchmark)

add_executable(analysis_bench AnalysisBench.cpp)
target_link_libraries(analysis_bench PRIVATE thead::analysis thead::talent thead::model thead::session thead::media benchmark::benchmark)
target_compile_definitions(analysis_bench PRIVATE THEAD_SHARED_DATA_DIR="${THEAD_SHARED_DATA_DIR}" THEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(mesh_bench MeshBench.cpp)
target_link_libraries(mesh_bench PRIVATE thead::mesh benchmark::benchmark_main)

add_executable(scale_bench ScaleBench.cpp)
target_link_libraries(scale_bench PRIVATE thead::player thead::synthesis thead::talent thead::pipeline thead::database thead::model thead::mesh benchmark::benchmark)
target_compile_definitions(scale_bench PRIVATE THEAD_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_executable(scale_curves ScaleCurves.cpp)
target_link_libraries(scale_curves PRIVATE thead::plot nlohmann_json::nlohmann_json opencv_core)

# thead serve under load on loopback (not Google Benchmark: a load run with its table).
add_executable(serve_load ServeLoad.cpp)
target_include_directories(serve_load PRIVATE ${PROJECT_SOURCE_DIR}/tests/service)
target_link_libraries(serve_load PRIVATE thead::speech thead::media Boost::headers nlohmann_json::nlohmann_json CLI11::CLI11 Threads::Threads)
add_dependencies(serve_load thead)
