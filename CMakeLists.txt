cmake_minimum_required(VERSION 3.18)
project(healdem VERSION 0.1.0 LANGUAGES CXX)

# healdem: a DEM engine for particulate self-healing materials (Herbst & Luding 2008),
# built in YADE's image. One build: the C++ core, the Python module, the C++ tests.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)
# No fused multiply-adds behind our back: the one-thread and several-thread paths of the
# interaction loop must round identically (bit-identical results for any thread count).
add_compile_options(-ffp-contract=off)
# The interaction loop's step is one large function per effect set, with the pair kernel inlined
# in three loops (one thread, cross entries, block). InteractionLoop.cpp sits at GCC's default
# limit on how much inlining may grow a translation unit (inline-unit-growth=40; 45 already inlines
# all of it), so unrelated changes moved calls out of line (10-13 % of a 2-thread step,
# doc/benchmarks/log.md, run of 2026-12-17 (a)). 200 leaves a wide margin.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(--param=inline-unit-growth=200)
endif()
# healdem is built on the machine that runs it (scripts/setup.sh), so it may use all of that
# machine's instructions (AVX2: 1-2 % over an x86-64-v3 build in the last measurement,
# doc/benchmarks/log.md run of 2026-12-17 (b); no FMA, contraction is off). Turn off to build a
# binary for other machines.
option(HEALDEM_NATIVE "Compile for this machine's CPU (-march=native)" ON)
if(HEALDEM_NATIVE)
  add_compile_options(-march=native)
endif()

# Debian's interpreter, the one Debian's python3-* packages and YADE use; the python3 first on
# PATH may be another one without them.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# The C++ core (YADE's layout: pkg/core, pkg/common, pkg/dem).
file(GLOB HEALDEM_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/pkg/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pkg/common/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pkg/dem/*.cpp)
find_package(OpenMP REQUIRED COMPONENTS CXX)
add_library(healdem_core STATIC ${HEALDEM_CORE_SOURCES})
target_include_directories(healdem_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/pkg)
target_link_libraries(healdem_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
target_compile_definitions(healdem_core PUBLIC HEALDEM_VERSION="${PROJECT_VERSION}")
# sqrt without the errno branch (healdem never reads errno from math functions).
target_compile_options(healdem_core PUBLIC -fno-math-errno)

# The Python package, assembled in the build tree (build/python/healdem) so that tests can run
# against exactly what was just built, and installed where /usr/bin/python3 (and yade) look.
set(HEALDEM_PY_BUILD_DIR ${CMAKE_BINARY_DIR}/python/healdem)
pybind11_add_module(_healdem py/_healdem.cpp py/bind_scene.cpp)
target_link_libraries(_healdem PRIVATE healdem_core)
set_target_properties(_healdem PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${HEALDEM_PY_BUILD_DIR})
file(GLOB HEALDEM_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/py/healdem/*.py)
add_custom_target(healdem_py ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HEALDEM_PY_BUILD_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${HEALDEM_PY_SOURCES} ${HEALDEM_PY_BUILD_DIR}
  DEPENDS ${HEALDEM_PY_SOURCES}
  COMMENT "Assembling the healdem Python package in ${HEALDEM_PY_BUILD_DIR}")
add_custom_target(healdem_build_info ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${HEALDEM_PY_BUILD_DIR}/_build.py
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/BuildInfo.cmake
  DEPENDS healdem_py
  COMMENT "Recording the source's commit in ${HEALDEM_PY_BUILD_DIR}/_build.py")

set(HEALDEM_PYTHON_INSTALL_DIR
  "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
  CACHE STRING "Install folder of the healdem package, relative to CMAKE_INSTALL_PREFIX")
install(TARGETS _healdem LIBRARY DESTINATION ${HEALDEM_PYTHON_INSTALL_DIR}/healdem)
install(FILES ${HEALDEM_PY_SOURCES} ${HEALDEM_PY_BUILD_DIR}/_build.py DESTINATION ${HEALDEM_PYTHON_INSTALL_DIR}/healdem)
# The `healdem` command beside `python3 -m healdem`, for Debian's interpreter.
configure_file(py/healdem_command.in ${CMAKE_BINARY_DIR}/healdem @ONLY)
install(PROGRAMS ${CMAKE_BINARY_DIR}/healdem DESTINATION bin)

option(HEALDEM_TESTS "Build the C++ tests" ON)
if(HEALDEM_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
  file(GLOB HEALDEM_CPP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp/test_*.cpp)
  add_executable(healdem_tests ${HEALDEM_CPP_TESTS})
  target_link_libraries(healdem_tests PRIVATE healdem_core GTest::gtest_main)
  gtest_discover_tests(healdem_tests)
endif()
