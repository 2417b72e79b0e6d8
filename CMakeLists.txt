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
option(PLCR_WERROR "Treat compiler warnings as errors (.ci/run turns it on)" OFF)
# libFuzzer harnesses (fuzz/, run by scripts/fuzz). PLCR_FUZZ needs clang: everything is built
# with ASan + UBSan and libFuzzer's coverage instrumentation, and one plcr_fuzz_<name> per target.
# fuzz/fuzz_targets.cc also goes into plcr_tests, which replays fuzz/corpus and fuzz/crashes.
option(PLCR_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only; ASan + UBSan)" OFF)
# Warnings on every target of the project: the layers, the executable, the tests, the fuzzers.
add_compile_options(-Wall -Wextra)
if(PLCR_WERROR)
  add_compile_options(-Werror)
endif()
if(PLCR_SANITIZE)
  # -g1 (line tables only): the reports keep file and line, and the build takes a third less time
  # than with -g (src/model/lrr.cc: 47 s against 74 s here), which is most of .ci/run's time.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PLCR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PLCR_FUZZ=ON needs clang (libFuzzer), but CMAKE_CXX_COMPILER is "
                        "${CMAKE_CXX_COMPILER} (${CMAKE_CXX_COMPILER_ID}); configure a fresh build "
                        "directory with CC=clang CXX=clang++ (scripts/fuzz does)")
  endif()
  # Every target is instrumented (the harnesses link the libraries with -fsanitize=fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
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

# The Python module plcr (python/, docs/python.md): AUTO builds it when pybind11 and Python 3's
# development files are found (Debian: pybind11-dev python3-dev), and not in the sanitizer and
# fuzzer builds; ON requires them. It links the static layers, so they are then position-independent
# code (-fno-semantic-interposition: inlined as in the executable's PIE; plcr bench within 1%).
set(PLCR_PYTHON AUTO CACHE STRING "Build the Python module (python/): AUTO, ON or OFF")
set_property(CACHE PLCR_PYTHON PROPERTY STRINGS AUTO ON OFF)
set(PLCR_BUILD_PYTHON OFF)
if(PLCR_PYTHON STREQUAL "AUTO" AND (PLCR_SANITIZE OR PLCR_TSAN OR PLCR_FUZZ))
  message(STATUS "plcr: the Python module is not built in a sanitizer or fuzzer build (PLCR_PYTHON=AUTO)")
elseif(PLCR_PYTHON)  # ON or AUTO
  # Debian's pybind11 and numpy go with Debian's Python: prefer /usr/bin/python3 over another one
  # first on the PATH (a pyenv's, a virtualenv's without numpy), unless Python3_EXECUTABLE is given.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3 AND EXISTS /usr/include/pybind11)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(PLCR_BUILD_PYTHON ON)
    message(STATUS "plcr: building the Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}, "
                   "pybind11 ${pybind11_VERSION})")
  else()
    set(missing "")
    if(NOT Python3_FOUND)
      list(APPEND missing "Python 3's development files (Debian: python3-dev)")
    endif()
    if(NOT pybind11_FOUND)
      list(APPEND missing "pybind11 (Debian: pybind11-dev)")
    endif()
    list(JOIN missing " and " missing)
    if(PLCR_PYTHON STREQUAL "AUTO")
      message(STATUS "plcr: not building the Python module: ${missing} not found")
    else()
      message(FATAL_ERROR "PLCR_PYTHON=ON: ${missing} not found")
    endif()
  endif()
endif()
if(PLCR_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

# The layers (docs/architecture.md), one static library each, bottom up; each links only the
# layers below it. A layer's headers are seen through its own include root, a folder in the build
# tree (build/include/<layer>/<layer>/) holding a link to each of its public headers
# (src/<layer>/*.h), so `#include "model/train.h"` resolves only in targets that link plcr_model:
# an include the wrong way up fails to compile. Headers in src/<layer>/internal/ are the layer's
# own: its sources include them as "internal/x.h", nothing else sees them.
set(PLCR_INCLUDE_ROOT ${PROJECT_BINARY_DIR}/include)
function(plcr_add_layer layer dir)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "PUBLIC;PRIVATE;EXCLUDE")
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${dir}/*.cc)
  foreach(excluded ${arg_EXCLUDE})
    list(REMOVE_ITEM sources ${PROJECT_SOURCE_DIR}/${dir}/${excluded})
  endforeach()
  set(root ${PLCR_INCLUDE_ROOT}/${layer}/${layer})
  if(IS_SYMLINK ${root})  # a build tree of before the per-header links: the folder's link
    file(REMOVE ${root})
  endif()
  file(MAKE_DIRECTORY ${root})
  file(GLOB links ${root}/*.h)  # the links of headers moved or removed since the last configure go
  foreach(link ${links})
    get_filename_component(name ${link} NAME)
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${dir}/${name})
      file(REMOVE ${link})
    endif()
  endforeach()
  file(GLOB headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${dir}/*.h)
  foreach(header ${headers})
    get_filename_component(name ${header} NAME)
    file(CREATE_LINK ${header} ${root}/${name} SYMBOLIC)
  endforeach()
  add_library(plcr_${layer} STATIC ${sources})
  add_library(plcr::${layer} ALIAS plcr_${layer})
  target_include_directories(plcr_${layer} PUBLIC ${PLCR_INCLUDE_ROOT}/${layer})
  if(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/internal)  # its own root: "internal/x.h" for its sources only
    file(MAKE_DIRECTORY ${PLCR_INCLUDE_ROOT}/${layer}-internal)
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir}/internal ${PLCR_INCLUDE_ROOT}/${layer}-internal/internal SYMBOLIC)
    target_include_directories(plcr_${layer} PRIVATE ${PLCR_INCLUDE_ROOT}/${layer}-internal)
  endif()
  target_link_libraries(plcr_${layer} PUBLIC ${arg_PUBLIC} PRIVATE ${arg_PRIVATE})
endfunction()

plcr_add_layer(util src/util PUBLIC fmt::fmt Threads::Threads PRIVATE TBB::tbb)
plcr_add_layer(skeleton src/skeleton PUBLIC plcr_util Eigen3::Eigen)
# Track association of 2D detections (skeleton/keypoints_2d.h) over frames: no model, no files.
plcr_add_layer(tracking src/tracking PUBLIC plcr_skeleton)
plcr_add_layer(model src/model PUBLIC plcr_skeleton)
plcr_add_layer(reconstruct src/reconstruct PUBLIC plcr_model)
plcr_add_layer(io src/io PUBLIC plcr_reconstruct nlohmann_json::nlohmann_json)
plcr_add_layer(video src/video PUBLIC plcr_skeleton
               PRIVATE PkgConfig::LIBAV ${OPENCV_IMGPROC_LIBRARY} ${OPENCV_CORE_LIBRARY})
target_include_directories(plcr_video SYSTEM PRIVATE ${OPENCV_INCLUDE_DIR})
plcr_add_layer(eval src/eval PUBLIC plcr_io PRIVATE TBB::tbb)
plcr_add_layer(pipeline pipeline PUBLIC plcr_io plcr_video plcr_tracking PRIVATE TBB::tbb)
# plcr batch: many plcr video runs as child processes, their records, resume, Slurm scripts.
plcr_add_layer(batch src/batch PUBLIC plcr_pipeline)
plcr_add_layer(cli src/cli EXCLUDE main.cc PUBLIC plcr_batch plcr_pipeline plcr_eval CLI11::CLI11 PRIVATE TBB::tbb)
target_compile_definitions(plcr_cli PRIVATE PLCR_VERSION="${PROJECT_VERSION}")
# Everything, for the tests and tools that use several layers.
add_library(plcr_core INTERFACE)
add_library(plcr::core ALIAS plcr_core)
target_link_libraries(plcr_core INTERFACE plcr_cli)
if(PLCR_NATIVE)
  target_compile_options(plcr_util PUBLIC -march=native)
endif()

add_executable(plcr src/cli/main.cc)
target_link_libraries(plcr PRIVATE plcr::cli)
# The bundled models beside the executable in the build tree (io/model_file.cc, BundledModelDir);
# installed, they are <prefix>/share/plcr/models.
if(NOT PROJECT_BINARY_DIR STREQUAL PROJECT_SOURCE_DIR)  # in the source tree they are there already
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/models ${PROJECT_BINARY_DIR}/models SYMBOLIC)
endif()
# Fixed folders: BundledModelDir looks for ../share/plcr/models from the executable.
install(TARGETS plcr RUNTIME DESTINATION bin)
install(DIRECTORY models/ DESTINATION share/plcr/models)

if(PLCR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test executable per layer (tests/<folder>/ -> plcr_<folder>_tests), linked to that layer
  # only, so a test cannot reach above the layer it tests; its tests carry the folder's name as a
  # label (ctest -L io). Besides, by a list of names: shared-data, the tests that read ../shared
  # (the CMU data and the real clips; each skips naming the folder when it is absent); slow, those
  # that take 10 s or more here (2 busy cores); unit, all the others (fixtures of tests/ only).
  # tests/common: header-only fixtures (a synthetic model, Eigen matchers, running the executable)
  # and the check that a failed SetUpTestSuite fails its tests (an object library: every executable).
  set(PLCR_SHARED_DATA_TESTS "BvhShared.*:KeypointsReal.*:VideoIoShared.*:Manifest.RealFile:Tracking.RealAlphaPoseFileGetsDistinctIdsPerFrame")
  set(PLCR_SLOW_TESTS "BadInput.OversizedAndNonRegularKeypointFiles:BatchTruth.KilledAtRandomMomentsAndResumedEndsAsACleanRun:Batch.TaskIndexAndChunkPickTheClipsAndMergeEqualsTheLocalBatch:Batch.AStoppedBatchIsFinishedByTheNextRunWithoutRedoingFinishedClips:VideoInputs.DecoderLinesDoNotReachStderr:VideoInputs.LiftPrintsProgressIntoALog")
  # Sanitizers run the tests several times slower: their timeouts grow with them.
  if(PLCR_SANITIZE OR PLCR_TSAN)
    set(PLCR_TEST_TIMEOUT_SCALE 8)
  else()
    set(PLCR_TEST_TIMEOUT_SCALE 1)
  endif()
  add_library(plcr_test_support OBJECT tests/common/suite_setup_check.cc)
  target_link_libraries(plcr_test_support PRIVATE GTest::gtest)
  function(plcr_add_tests folder)
    cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "LINK_LIBS;SOURCES")
    file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${folder}/*_test.cc)
    set(target plcr_${folder}_tests)
    add_executable(${target} ${sources} ${arg_SOURCES} $<TARGET_OBJECTS:plcr_test_support>)
    target_link_libraries(${target} PRIVATE ${arg_LINK_LIBS} GTest::gmock GTest::gtest GTest::gtest_main)
    target_compile_definitions(${target} PRIVATE
        PLCR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        PLCR_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
        PLCR_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
        PLCR_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz"
        PLCR_TEST_BINARY_NAME="${target}"
        PLCR_BINARY="$<TARGET_FILE:plcr>")
    add_dependencies(${target} plcr)  # the tests that run the executable
    # Labels and timeouts are set by a file of our own included after the discovered tests: CMake
    # 3.25's PROPERTIES passes a list on as words (LABELS "unit;io" became LABELS unit, io, ...).
    math(EXPR unit_timeout "120 * ${PLCR_TEST_TIMEOUT_SCALE}")
    math(EXPR shared_timeout "300 * ${PLCR_TEST_TIMEOUT_SCALE}")
    math(EXPR slow_timeout "600 * ${PLCR_TEST_TIMEOUT_SCALE}")
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${PLCR_SHARED_DATA_TESTS}:${PLCR_SLOW_TESTS}"
                         TEST_LIST ${target}_unit)
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "${PLCR_SHARED_DATA_TESTS}"
                         TEST_LIST ${target}_shared)
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "${PLCR_SLOW_TESTS}" TEST_LIST ${target}_slow)
    set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
    set(labels "")
    foreach(kind unit shared slow)
      set(label ${kind})
      if(kind STREQUAL "shared")
        set(label shared-data)
      endif()
      string(APPEND labels "if(${target}_${kind})\n  set_tests_properties(\${${target}_${kind}} PROPERTIES "
                           "LABELS \"${label};${folder}\" TIMEOUT ${${kind}_timeout})\nendif()\n")
    endforeach()
    file(WRITE ${labels_file} "${labels}")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
  endfunction()
  if(PLCR_TSAN)  # ThreadSanitizer is run on the threaded code only: the pipeline's tests (and the tracker's)
    plcr_add_tests(tracking LINK_LIBS plcr::tracking)
    plcr_add_tests(pipeline LINK_LIBS plcr::pipeline)
  else()
    plcr_add_tests(util LINK_LIBS plcr::util)
    plcr_add_tests(skeleton LINK_LIBS plcr::skeleton)
    plcr_add_tests(tracking LINK_LIBS plcr::tracking)
    plcr_add_tests(model LINK_LIBS plcr::model)
    plcr_add_tests(reconstruct LINK_LIBS plcr::reconstruct)
    plcr_add_tests(io LINK_LIBS plcr::io)
    plcr_add_tests(video LINK_LIBS plcr::video)
    plcr_add_tests(eval LINK_LIBS plcr::eval)
    plcr_add_tests(pipeline LINK_LIBS plcr::pipeline)
    plcr_add_tests(batch LINK_LIBS plcr::batch)
    plcr_add_tests(cli LINK_LIBS plcr::cli)
    # The fuzz targets' bodies (fuzz/fuzz_targets.cc) replay fuzz/corpus and fuzz/crashes.
    plcr_add_tests(fuzz LINK_LIBS plcr::batch SOURCES fuzz/fuzz_targets.cc)
    target_include_directories(plcr_fuzz_tests PRIVATE ${PROJECT_SOURCE_DIR})
  endif()
  # plcr batch on a one-node Slurm started by the script (root and the Slurm
  # packages, .ci/packages-slurm; skipped with exit 77 otherwise).
  add_test(NAME slurm.array_job
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/slurm/run_slurm_test.sh $<TARGET_FILE:plcr> ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm.array_job PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS "slow")
  # Blender's own glTF importer on plcr video's track_<id>.glb (blender from .ci/packages-tools;
  # skipped with exit 77 without it; label external: not run under the sanitizers).
  add_test(NAME blender.import_glb
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/blender/run_blender_test.sh $<TARGET_FILE:plcr> ${PROJECT_SOURCE_DIR})
  set_tests_properties(blender.import_glb PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS "external")
  # report.html in headless Chromium (.ci/packages-tools; skipped with exit 77 without it).
  add_test(NAME report.browser
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/report/run_report_test.sh $<TARGET_FILE:plcr> ${PROJECT_SOURCE_DIR})
  set_tests_properties(report.browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS "external")
  # Installs to a temporary prefix and runs the installed plcr with its bundled model.
  add_test(NAME install.bundled_model
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/install/run_installed.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(install.bundled_model PROPERTIES TIMEOUT 120 LABELS "unit")
  # The layering of the include roots: the wrong way up and a layer's internal/ headers do not compile.
  add_test(NAME layers.includes
           COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DROOT=${PLCR_INCLUDE_ROOT}
                   -DEIGEN=${EIGEN3_INCLUDE_DIR} -DWORK=${PROJECT_BINARY_DIR}/layers_check
                   -P ${PROJECT_SOURCE_DIR}/tests/layers/check_includes.cmake)
  set_tests_properties(layers.includes PROPERTIES TIMEOUT 120 LABELS "unit")
endif()

set(PLCR_FUZZ_TARGETS bvh manifest batch_manifest batch_json keypoints_csv openpose coco mmpose yolo mediapipe model model_payload mapping camera_metadata)
if(PLCR_FUZZ)
  add_library(plcr_fuzz_targets STATIC fuzz/fuzz_targets.cc)
  target_include_directories(plcr_fuzz_targets PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(plcr_fuzz_targets PUBLIC plcr::batch)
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
target_link_libraries(plcr_fuzz_make_model_seeds PRIVATE plcr::io)

# The Python module, its install and its test python.pytest (python/CMakeLists.txt).
if(PLCR_BUILD_PYTHON)
  add_subdirectory(python)
endif()
