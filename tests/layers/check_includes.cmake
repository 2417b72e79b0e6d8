# The layering the build promises (CMakeLists.txt, plcr_add_layer), checked by
# compiling one-line files: a public header of a layer compiles with the include
# roots of that layer and those below; the same header with only the roots
# below it does not (an include the wrong way up); a layer's internal/ header
# does not compile from anywhere outside it.
#   cmake -DCXX=<compiler> -DROOT=<build>/include -DEIGEN=<dir> -DWORK=<dir> -P check_includes.cmake
function(try_include name header result)
  set(flags "")
  foreach(layer ${ARGN})
    list(APPEND flags "-I${ROOT}/${layer}")
  endforeach()
  set(file "${WORK}/${name}.cc")
  file(WRITE ${file} "#include \"${header}\"\n")
  execute_process(COMMAND ${CXX} -std=c++20 -fsyntax-only ${flags} -isystem ${EIGEN} ${file}
                  RESULT_VARIABLE code OUTPUT_QUIET ERROR_VARIABLE errors)
  if(result STREQUAL "compiles" AND NOT code EQUAL 0)
    message(FATAL_ERROR "${header} with the roots of ${ARGN} should compile:\n${errors}")
  endif()
  if(result STREQUAL "fails" AND code EQUAL 0)
    message(FATAL_ERROR "${header} with only the roots of ${ARGN} compiled: the layering leaks")
  endif()
  message(STATUS "${header} [${ARGN}]: ${result}, as it should")
endfunction()
file(MAKE_DIRECTORY ${WORK})
set(to_reconstruct reconstruct model skeleton util)
try_include(public reconstruct/reconstruct.h compiles ${to_reconstruct})
try_include(wrong_way reconstruct/reconstruct.h fails model skeleton util)
try_include(internal reconstruct/pmp_solver.h fails ${to_reconstruct} io pipeline)
try_include(internal_path reconstruct/internal/pmp_solver.h fails ${to_reconstruct} io pipeline)
try_include(io_internal io/keypoints_internal.h fails io ${to_reconstruct})
# Track association is a layer of its own above skeleton: it sees the 2D
# keypoint types, not io (nor the model or the reconstruction).
set(to_tracking tracking skeleton util)
try_include(tracking tracking/tracking.h compiles ${to_tracking})
try_include(tracking_wrong_way tracking/tracking.h fails skeleton util)
try_include(tracking_no_io io/keypoints.h fails ${to_tracking})
try_include(tracking_no_reconstruct reconstruct/reconstruct.h fails ${to_tracking})
try_include(keypoints_2d skeleton/keypoints_2d.h compiles skeleton util)
# The world frame and the mapping's rounds are reconstruct's: no io, no video.
try_include(world reconstruct/world_trajectory.h compiles ${to_reconstruct})
try_include(mapping_rounds reconstruct/detector_mapping_fit.h compiles ${to_reconstruct})
# No public header (a link in a layer's include root) includes a layer's
# internal/ header: it would not compile outside the layer. Links of headers
# moved away since the build tree was made point nowhere and are passed over.
file(GLOB roots LIST_DIRECTORIES true ${ROOT}/*)
set(public_headers "")
foreach(root ${roots})
  get_filename_component(layer ${root} NAME)
  if(NOT layer MATCHES "-internal$")  # <layer>-internal/internal: the layer's own
    file(GLOB headers ${root}/${layer}/*.h)
    list(APPEND public_headers ${headers})
  endif()
endforeach()
list(LENGTH public_headers count)
if(count LESS 50)
  message(FATAL_ERROR "only ${count} public headers under ${ROOT}: not a configured build tree")
endif()
foreach(header ${public_headers})
  if(NOT EXISTS ${header})
    continue()
  endif()
  file(STRINGS ${header} internal_includes REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]([a-z_]+/)?internal/")
  if(internal_includes)
    message(FATAL_ERROR "${header} is public but includes an internal header: ${internal_includes}")
  endif()
endforeach()
message(STATUS "${count} public headers, none includes an internal/ header, as it should be")
