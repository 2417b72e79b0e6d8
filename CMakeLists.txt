cmake_minimum_required(VERSION 3.18)
project(plcr VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(PLCR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PLCR_NATIVE "Compile for this CPU (-march=native)" OFF)
option(PLCR_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(PLCR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

option(PLCR_TSAN "Build with ThreadSanitizer (not with PLCR_SANITIZE)" OFF)
if(PLCR_TSAN)
  if(PLCR_SANITIZE)
    message(FATAL_ERROR "PLCR_TSAN and PLCR_SANITIZE cannot be combined")
  endif()
  # -O1 -g1: a quicker build of readable reports (only the pipeline tests run under it).
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -O1 -g1)
  add_link_options(-fsanitize=thread)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
# FFmpeg has no CMake config: pkg-config (style.md).
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
# OpenCV for drawing only: core + imgproc (the -dev packages of the two modules; no OpenCVConfig needed).
find_path(OPENCV_INCLUDE_DIR opencv2/imgproc.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(OPENCV_CORE_LIBRARY opencv_core REQUIRED)
find_library(OPENCV_IMGPROC_LIBRARY opencv_imgproc REQUIRED)

# Every .cc under src/ except the executable's main goes into the one library.
file(GLOB_RECURSE PLCR_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cc ${CMAKE_SOURCE_DIR}/pipeline/*.cc)
list(FILTER PLCR_CORE_SOURCES EXCLUDE REGEX ".*/src/cli/main\\.cc$")
add_library(plcr_core STATIC ${PLCR_CORE_SOURCES})
add_library(plcr::core ALIAS plcr_core)
target_include_directories(plcr_core PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR})
target_include_directories(plcr_core SYSTEM PRIVATE ${OPENCV_INCLUDE_DIR})
target_link_libraries(plcr_core PUBLIC Eigen3::Eigen CLI11::CLI11 nlohmann_json::nlohmann_json
                                       fmt::fmt Threads::Threads TBB::tbb)
target_link_libraries(plcr_core PRIVATE PkgConfig::LIBAV ${OPENCV_IMGPROC_LIBRARY} ${OPENCV_CORE_LIBRARY})
target_compile_options(plcr_core PRIVATE -Wall -Wextra)
target_compile_definitions(plcr_core PUBLIC PLCR_VERSION="${PROJECT_VERSION}"
                           PLCR_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(PLCR_NATIVE)
  target_compile_options(plcr_core PUBLIC -march=native)
endif()

add_executable(plcr src/cli/main.cc)
target_link_libraries(plcr PRIVATE plcr::core)

if(PLCR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE PLCR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*_test.cc)
  if(PLCR_TSAN)  # ThreadSanitizer is run on the threaded code only: the pipeline's tests
    file(GLOB PLCR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/pipeline/*_test.cc)
  endif()
  add_executable(plcr_tests ${PLCR_TEST_SOURCES})
  target_link_libraries(plcr_tests PRIVATE plcr::core GTest::gtest GTest::gtest_main)
  target_compile_definitions(plcr_tests PRIVATE
      PLCR_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
      PLCR_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
      PLCR_BINARY="$<TARGET_FILE:plcr>")
  add_dependencies(plcr_tests plcr)
  include(GoogleTest)
  gtest_discover_tests(plcr_tests DISCOVERY_TIMEOUT 60)
  # plcr batch on a one-node Slurm started by the script (root and the Slurm
  # packages, .ci/packages-slurm; skipped with exit 77 otherwise).
  add_test(NAME slurm.array_job
           COMMAND sh ${CMAKE_SOURCE_DIR}/tests/slurm/run_slurm_test.sh $<TARGET_FILE:plcr> ${CMAKE_SOURCE_DIR})
  set_tests_properties(slurm.array_job PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# libFuzzer harnesses (fuzz/, run by scripts/fuzz). PLCR_FUZZ needs clang: everything is built
# with ASan + UBSan and libFuzzer's coverage instrumentation, and one plcr_fuzz_<name> per target.
# fuzz/fuzz_targets.cc also goes into plcr_tests, which replays fuzz/corpus and fuzz/crashes.
option(PLCR_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only; ASan + UBSan)" OFF)
set(PLCR_FUZZ_TARGETS bvh manifest keypoints_csv openpose coco model model_payload mapping)
if(PLCR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PLCR_FUZZ=ON needs clang (libFuzzer), but CMAKE_CXX_COMPILER is "
                        "${CMAKE_CXX_COMPILER} (${CMAKE_CXX_COMPILER_ID}); configure a fresh build "
                        "directory with CC=clang CXX=clang++ (scripts/fuzz does)")
  endif()
  # PUBLIC: the library, and everything that links it, is instrumented.
  target_compile_options(plcr_core PUBLIC -fsanitize=fuzzer-no-link,address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(plcr_core INTERFACE -fsanitize=address,undefined)
  add_library(plcr_fuzz_targets STATIC fuzz/fuzz_targets.cc)
  target_link_libraries(plcr_fuzz_targets PUBLIC plcr::core)
  add_custom_target(plcr_fuzzers)
  foreach(name ${PLCR_FUZZ_TARGETS})
    add_executable(plcr_fuzz_${name} fuzz/${name}_fuzzer.cc)
    target_link_libraries(plcr_fuzz_${name} PRIVATE plcr_fuzz_targets)
    target_link_options(plcr_fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(plcr_fuzzers plcr_fuzz_${name})
  endforeach()
endif()
# Writes the small seed models of fuzz/corpus/model (not built by default).
add_executable(plcr_fuzz_make_model_seeds EXCLUDE_FROM_ALL fuzz/make_model_seeds.cc)
target_link_libraries(plcr_fuzz_make_model_seeds PRIVATE plcr::core)
if(PLCR_BUILD_TESTS)
  target_sources(plcr_tests PRIVATE fuzz/fuzz_targets.cc)
  target_compile_definitions(plcr_tests PRIVATE PLCR_FUZZ_DIR="${CMAKE_SOURCE_DIR}/fuzz")
endif()
