# Fuzz targets (libFuzzer, thesis-independent hardening, issue 29): one per reader of outside
# data. Built only with THEAD_BUILD_FUZZ=ON under clang, the whole project then compiled with
# AddressSanitizer and UndefinedBehaviorSanitizer (scripts/fuzz.sh configures and runs it). Target
# NAME is the program fuzz_NAME; its seeds are corpus/NAME/, its dictionary NAME.dict if any.

find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)  # the catalog target damages the catalog by SQL
add_custom_target(fuzz_all)

function(thead_fuzz_target name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE THEAD_FUZZ_GENERIC_HEAD="${THEAD_RESOURCE_DIR}/model/generic"
    THEAD_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(fuzz_all fuzz_${name})
endfunction()


thead_fuzz_target(labels thead::labels)
thead_fuzz_target(markup thead::speech)
thead_fuzz_target(cmudict thead::phonetics)
thead_fuzz_target(visemes thead::phonetics)
thead_fuzz_target(boundary_model thead::speech)
thead_fuzz_target(session thead::session)
thead_fuzz_target(calibration thead::geometry)
thead_fuzz_target(mask_contours thead::model)
thead_fuzz_target(head_model thead::mesh)
thead_fuzz_target(head_obj thead::mesh)
thead_fuzz_target(mesh thead::mesh)
thead_fuzz_target(search_settings thead::synthesis)
thead_fuzz_target(analysis_training thead::analysis)
thead_fuzz_target(face_track thead::analysis)
thead_fuzz_target(motion_library thead::player)
thead_fuzz_target(grain thead::player)
thead_fuzz_target(video_index thead::media)
thead_fuzz_target(closure_review thead::database)
thead_fuzz_target(catalog thead::database thead::synthesis PkgConfig::SQLITE3)
thead_fuzz_target(open_cache thead::player)
thead_fuzz_target(synth_request thead::service)
thead_fuzz_target(feed thead::service)
thead_fuzz_target(animation_params thead::service)
