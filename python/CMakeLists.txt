# The Python module plcr (docs/python.md): the package plcr/ (__init__.py) around the extension
# plcr._plcr (plcr_module.cc), linked to the static layers up to the pipeline.
#
# Where it is installed under the prefix: lib/python3.X/dist-packages on Debian (its python3 looks
# there under /usr and /usr/local), else lib/python3.X/site-packages; PLCR_PYTHON_INSTALL_DIR changes it.
if(Python3_SITEARCH MATCHES "dist-packages")
  set(site "dist-packages")
else()
  set(site "site-packages")
endif()
set(PLCR_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${site}"
    CACHE STRING "Where cmake --install puts the Python package plcr (relative: under the prefix)")
if(IS_ABSOLUTE "${PLCR_PYTHON_INSTALL_DIR}")
  set(package_dir "${PLCR_PYTHON_INSTALL_DIR}/plcr")
else()
  set(package_dir "${CMAKE_INSTALL_PREFIX}/${PLCR_PYTHON_INSTALL_DIR}/plcr")
endif()
# The bundled models from the module's folder, as the executable finds them from its own
# (io/model_file.h BundledModelDir): the build tree's <build>/models, else <prefix>/share/plcr/models.
file(RELATIVE_PATH installed_models "${package_dir}" "${CMAKE_INSTALL_PREFIX}/share/plcr/models")

# In the build tree: <build>/python/plcr/ holds the extension and a link to __init__.py
# (PYTHONPATH=<build>/python).
set(PLCR_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
pybind11_add_module(plcr_python MODULE NO_EXTRAS plcr_module.cc)
target_link_libraries(plcr_python PRIVATE plcr::pipeline)
set_target_properties(plcr_python PROPERTIES OUTPUT_NAME _plcr LIBRARY_OUTPUT_DIRECTORY ${PLCR_PYTHON_BUILD_DIR}/plcr)
target_compile_definitions(plcr_python PRIVATE PLCR_PYTHON_BUILD_MODELS="../../models"
                                               PLCR_PYTHON_INSTALLED_MODELS="${installed_models}")
file(MAKE_DIRECTORY ${PLCR_PYTHON_BUILD_DIR}/plcr)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/plcr/__init__.py ${PLCR_PYTHON_BUILD_DIR}/plcr/__init__.py SYMBOLIC)

install(TARGETS plcr_python LIBRARY DESTINATION ${PLCR_PYTHON_INSTALL_DIR}/plcr)
install(FILES plcr/__init__.py DESTINATION ${PLCR_PYTHON_INSTALL_DIR}/plcr)

if(PLCR_BUILD_TESTS)
  # pytest on python/tests with the build tree's module; exit 77 (skipped) when this Python has no
  # numpy or pytest (Debian: python3-numpy python3-pytest).
  add_test(NAME python.pytest
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_pytest.sh ${Python3_EXECUTABLE} ${PLCR_PYTHON_BUILD_DIR}
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests $<TARGET_FILE:plcr>)
  set_tests_properties(python.pytest PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "external;python")
  # The installed module finds the installed models (a relative PLCR_PYTHON_INSTALL_DIR only: the test
  # installs into a temporary prefix).
  if(NOT IS_ABSOLUTE "${PLCR_PYTHON_INSTALL_DIR}")
    add_test(NAME python.installed
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_installed.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
                     ${Python3_EXECUTABLE} ${PLCR_PYTHON_INSTALL_DIR})
    set_tests_properties(python.installed PROPERTIES TIMEOUT 120 LABELS "external;python")
  endif()
endif()
