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
