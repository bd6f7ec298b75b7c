# stylemotion_test(NAME SOURCES... LIBS ...): one GoogleTest binary registered with ctest.
# Tests find the mocap data through STYLEMOTION_DATA_DIR and write only to their own
# working directory inside the build tree. A test that hangs fails after 5 minutes
# (the slowest takes under a minute) instead of ctest's default 25, which would eat
# CI's budget.
function(stylemotion_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  set(work_dir "${CMAKE_BINARY_DIR}/test_work/${name}")
  file(MAKE_DIRECTORY "${work_dir}")
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY "${work_dir}")
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "STYLEMOTION_DATA_DIR=${STYLEMOTION_DATA_DIR};STYLEMOTION_SOURCE_DIR=${PROJECT_SOURCE_DIR};STYLEMOTION_BINARY_DIR=${CMAKE_BINARY_DIR}"
    LABELS "${ARG_LABELS}"
    TIMEOUT 300)
endfunction()
