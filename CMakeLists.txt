cmake_minimum_required(VERSION 3.25)
project(StyleMotion VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

# On for local builds and benchmarks; turn it off for portable packages (Docker, .deb).
option(STYLEMOTION_NATIVE "Compile with -march=native" ON)
if(STYLEMOTION_NATIVE)
  add_compile_options(-march=native)
endif()
# AddressSanitizer + UndefinedBehaviorSanitizer for the tests (scripts/sanitize.sh).
# Off by default: several times slower. (No ThreadSanitizer: Debian's gRPC and abseil
# are not instrumented, so it would report their own synchronisation as races.)
option(STYLEMOTION_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(STYLEMOTION_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer builds of tests/fuzz (scripts/fuzz.sh; clang only): every library gets
# coverage instrumentation, ASan and UBSan, the fuzz targets libFuzzer's main.
option(STYLEMOTION_FUZZ "Build tests/fuzz as libFuzzer targets (clang)" OFF)
if(STYLEMOTION_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "STYLEMOTION_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # -UNDEBUG: the fuzzers also trip asserts (eigen_assert among them).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -UNDEBUG)
  add_link_options(-fsanitize=address,undefined)
endif()
# GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 intrinsics
# (avx512fintrin.h `__Y = __Y`), hundreds of lines per file that would bury real warnings.
add_compile_options(-Wall -Wextra -Wno-unused-parameter
                    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

# Where the CMU subject 105 clips live; the tests read them from here. The first
# configure takes $STYLEMOTION_DATA_DIR if it is set (scripts/fetch_cmu_data.sh).
if(DEFINED ENV{STYLEMOTION_DATA_DIR})
  set(stylemotion_default_data_dir "$ENV{STYLEMOTION_DATA_DIR}")
else()
  set(stylemotion_default_data_dir "${CMAKE_SOURCE_DIR}/../shared/data/cmu-subject105")
endif()
set(STYLEMOTION_DATA_DIR "${stylemotion_default_data_dir}"
    CACHE PATH "CMU subject 105 ASF/AMC folder")

find_package(Threads REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

include(CTest)
include(cmake/stylemotion_test.cmake)

add_subdirectory(common)
add_subdirectory(models)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(tests)
