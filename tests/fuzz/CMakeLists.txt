# Fuzz targets: parsers of files users supply (ASF, AMC, BVH), the CLI's style
# schedule, and every request a client can send the server, run on to frames.
# With STYLEMOTION_FUZZ (clang; scripts/fuzz.sh) they are libFuzzer binaries;
# otherwise each replays its committed corpus as a ctest, so an input that once
# broke a target stays a regression test in CI.
function(stylemotion_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  set(target ${name}_fuzzer)
  if(STYLEMOTION_FUZZ)
    add_executable(${target} ${name}_fuzzer.cc)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    set(replay_args -runs=0)
  else()
    add_executable(${target} ${name}_fuzzer.cc replay_main.cc)
    set(replay_args)
  endif()
  target_link_libraries(${target} PRIVATE ${ARG_LIBS})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  add_test(NAME fuzz_corpus_${name}
           COMMAND ${target} ${replay_args} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS "fuzz")
endfunction()

stylemotion_fuzz_target(asf LIBS stylemotion_mocap)
stylemotion_fuzz_target(amc LIBS stylemotion_mocap)
stylemotion_fuzz_target(bvh LIBS stylemotion_mocap)
stylemotion_fuzz_target(style_schedule LIBS stylemotion_client)
stylemotion_fuzz_target(requests LIBS stylemotion_server_lib)
target_compile_definitions(requests_fuzzer PRIVATE
                           STYLEMOTION_MODELS="${PROJECT_SOURCE_DIR}/models/trained")
