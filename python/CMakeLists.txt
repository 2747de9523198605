# The Python module intman (docs/design.md §16): the package build/python/intman,
# its pure-Python part (intman/*.py) beside the compiled _intman extension,
# which links the run and compare libraries in-process. Built for Debian's
# Python (its headers and NumPy): /usr/bin/python3 unless Python3_EXECUTABLE
# names another (a pyenv or venv Python first on PATH lacks Debian's NumPy).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module intman is built for")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module Development.Embed NumPy)
find_package(pybind11 2.10 CONFIG REQUIRED)  # uses the Python3 found above

set(INTMAN_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/intman)
# NO_EXTRAS: no link-time optimization (the archives it links have none).
pybind11_add_module(_intman MODULE NO_EXTRAS src/module.cpp src/records.cpp src/env.cpp)
target_include_directories(_intman PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(_intman PRIVATE intman_app intman_compare intman_environment)
target_compile_options(_intman PRIVATE ${INTMAN_WARNINGS})
# The archives' symbols stay inside the extension (no clash with another's fmt or JSON).
target_link_options(_intman PRIVATE -Wl,--exclude-libs,ALL)

# Policies written in Python (src/python_policy.hpp): a static library of the
# module and of the intman program, which embeds the interpreter for them
# (pybind11::embed, only here: a build without Python has none); the library
# itself links no libpython.
add_library(intman_python_policy STATIC src/python_policy.cpp)
target_include_directories(intman_python_policy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(intman_python_policy PUBLIC intman_controller intman_util pybind11::pybind11)
target_compile_options(intman_python_policy PRIVATE ${INTMAN_WARNINGS})
set_target_properties(intman_python_policy PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden)
target_link_libraries(_intman PRIVATE intman_python_policy)
target_link_libraries(intman PRIVATE intman_python_policy pybind11::embed)
target_compile_definitions(intman PRIVATE INTMAN_HAVE_PYTHON)
if(INTMAN_BUILD_BENCHMARKS)  # bench/python_policy_bench.cpp: needs the embedded interpreter
  find_package(benchmark REQUIRED)
  add_executable(python_policy_bench ${PROJECT_SOURCE_DIR}/bench/python_policy_bench.cpp)
  target_link_libraries(python_policy_bench PRIVATE intman_python_policy intman_app
    benchmark::benchmark pybind11::embed)
endif()
set_target_properties(_intman PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${INTMAN_PYTHON_PACKAGE_DIR})
add_dependencies(_intman intman_networks)

file(GLOB INTMAN_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/intman/*.py)
foreach(py ${INTMAN_PYTHON_SOURCES})
  get_filename_component(name ${py} NAME)
  configure_file(${py} ${INTMAN_PYTHON_PACKAGE_DIR}/${name} COPYONLY)
endforeach()

# Installed where the interpreter looks: PREFIX/lib/python3.X/dist-packages,
# on Debian's sys.path for the prefixes /usr and /usr/local.
set(INTMAN_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
  CACHE STRING "Where cmake --install puts the package intman (relative: under the prefix)")
# Component python: also installed alone (cmake --install build --component python).
install(TARGETS _intman LIBRARY DESTINATION ${INTMAN_PYTHON_INSTALL_DIR}/intman COMPONENT python)
install(FILES ${INTMAN_PYTHON_SOURCES} DESTINATION ${INTMAN_PYTHON_INSTALL_DIR}/intman
  COMPONENT python)

# The pytest suites, one ctest per file, with Debian's pytest on the build tree's package.
if(INTMAN_BUILD_TESTS)
  file(GLOB INTMAN_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test ${INTMAN_PYTHON_TESTS})
    get_filename_component(name ${test} NAME_WE)
    add_test(NAME python.${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${name} PROPERTIES ENVIRONMENT
      "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;INTMAN_EXE=$<TARGET_FILE:intman>;INTMAN_BUILD_DIR=${PROJECT_BINARY_DIR};INTMAN_PYTHON_INSTALL_DIR=${INTMAN_PYTHON_INSTALL_DIR}")
  endforeach()
endif()
