cmake_minimum_required(VERSION 3.25)
project(wearstep VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compiler

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(WEARSTEP_BUILD_TESTS "Build the Catch2 test suite" ON)
option(WEARSTEP_BUILD_BENCH "Build the benchmark programs of bench/ (CI builds them so they keep compiling)" OFF)
# The host's instruction set (AVX2, FMA, ...) and fused multiply-adds where the compiler finds
# them: the same bits for any thread count and split on one such build, other bits than the
# portable build's (docs/performance.md, "Native builds").
option(WEARSTEP_NATIVE "Compile for this host's instruction set (-march=native -ffp-contract=fast)" OFF)
if(WEARSTEP_NATIVE)
  add_compile_options(-march=native -ffp-contract=fast)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)

# Warnings as an interface target. No -ffast-math: results must be reproducible bit for bit.
add_library(wearstep_warnings INTERFACE)
target_compile_options(wearstep_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

# The engine: core, shape, geometry, contact, physics, state, sim. No HDF5, Boost or CGAL here.
file(GLOB WEARSTEP_ENGINE_SOURCES CONFIGURE_DEPENDS
  src/core/*.cpp src/shape/*.cpp src/geometry/*.cpp src/contact/*.cpp
  src/physics/*.cpp src/state/*.cpp src/sim/*.cpp)
add_library(wearstep_engine STATIC ${WEARSTEP_ENGINE_SOURCES})
target_include_directories(wearstep_engine PUBLIC include)
target_link_libraries(wearstep_engine PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE wearstep_warnings)
target_compile_definitions(wearstep_engine PUBLIC WEARSTEP_VERSION="${PROJECT_VERSION}")

# Wear: erosion of the blade mesh (pure mesh functions) and, in its own target, the only
# translation unit that includes CGAL (mesh validation and Hausdorff distance; slow to compile).
find_package(CGAL REQUIRED)
add_library(wearstep_validate STATIC src/wear/validate.cpp)
target_link_libraries(wearstep_validate PUBLIC wearstep_engine PRIVATE CGAL::CGAL)
file(GLOB WEARSTEP_WEAR_SOURCES CONFIGURE_DEPENDS src/wear/*.cpp)
list(FILTER WEARSTEP_WEAR_SOURCES EXCLUDE REGEX "/validate\\.cpp$")
add_library(wearstep_wear STATIC ${WEARSTEP_WEAR_SOURCES})
target_link_libraries(wearstep_wear PUBLIC wearstep_engine wearstep_validate PRIVATE wearstep_warnings)

# One unit of work, above sim and wear: the window, then the erosion of the blade.
file(GLOB WEARSTEP_RUN_SOURCES CONFIGURE_DEPENDS src/run/*.cpp)
add_library(wearstep_run STATIC ${WEARSTEP_RUN_SOURCES})
target_link_libraries(wearstep_run PUBLIC wearstep_wear PRIVATE wearstep_warnings)

# Input/output: case files (Boost.Program_options) and checkpoints (HDF5).
file(GLOB WEARSTEP_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
add_library(wearstep_io STATIC ${WEARSTEP_IO_SOURCES})
find_package(ZLIB REQUIRED)  # the checkpoint writer deflates chunks itself, in parallel
target_link_libraries(wearstep_io PUBLIC wearstep_engine wearstep_wear Boost::program_options PRIVATE HDF5::HDF5 ZLIB::ZLIB wearstep_warnings)

# The command line: one file per subcommand.
file(GLOB WEARSTEP_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(wearstep ${WEARSTEP_CLI_SOURCES})
target_link_libraries(wearstep PRIVATE wearstep_io wearstep_run wearstep_warnings)

# Benchmark of the super-quadric pair search alone, on the pairs of a checkpoint (bench/).
if(WEARSTEP_BUILD_BENCH)
  add_executable(wearstep_sq_search_bench bench/sq_search_bench.cpp)
  target_link_libraries(wearstep_sq_search_bench PRIVATE wearstep_io wearstep_warnings)
  # Cost of one pair search on synthetic touching pairs, cold and warm-started (no checkpoint).
  add_executable(wearstep_sq_pair_timing bench/sq_pair_timing.cpp)
  target_link_libraries(wearstep_sq_pair_timing PRIVATE wearstep_engine wearstep_warnings)
  target_include_directories(wearstep_sq_pair_timing PRIVATE tests/support)
  # The support function's powers: the C library against SLEEF's and Eigen's vector lanes.
  find_library(WEARSTEP_SLEEF_LIBRARY sleef)
  find_path(WEARSTEP_SLEEF_INCLUDE sleef.h)
  if(WEARSTEP_SLEEF_LIBRARY AND WEARSTEP_SLEEF_INCLUDE)
    add_executable(wearstep_libm_lanes bench/libm_lanes.cpp)
    target_include_directories(wearstep_libm_lanes PRIVATE ${WEARSTEP_SLEEF_INCLUDE})
    target_link_libraries(wearstep_libm_lanes PRIVATE ${WEARSTEP_SLEEF_LIBRARY} Eigen3::Eigen wearstep_warnings)
  else()
    message(STATUS "libsleef-dev not found: bench/libm_lanes.cpp is not built")
  endif()
endif()

if(WEARSTEP_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2.13 REQUIRED)
  include(Catch)
  # tests/ mirrors src/ (one folder per room); tests/support holds the fixtures and tolerances.
  file(GLOB_RECURSE WEARSTEP_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
  add_executable(wearstep_tests ${WEARSTEP_TEST_SOURCES})
  target_include_directories(wearstep_tests PRIVATE tests/support)
  target_link_libraries(wearstep_tests PRIVATE wearstep_io wearstep_run HDF5::HDF5 Catch2::Catch2 wearstep_warnings)
  target_compile_definitions(wearstep_tests PRIVATE
    WEARSTEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    WEARSTEP_CLI="$<TARGET_FILE:wearstep>")
  add_dependencies(wearstep_tests wearstep)
  # Tests that run the command line use 2 threads, so they run one at a time (RUN_SERIAL) and
  # never share the 2 cores; threads wait passively so a loaded machine cannot stall them.
  # "-w NoTests": an entry that matches no test case fails instead of passing empty.
  catch_discover_tests(wearstep_tests TEST_SPEC "~[run]" EXTRA_ARGS -w NoTests
                       PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
  catch_discover_tests(wearstep_tests TEST_SPEC "[run]" EXTRA_ARGS -w NoTests
                       PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive" RUN_SERIAL TRUE)
  # Every test case Catch2 lists is one CTest entry (a name CMake splits or mangles would not be).
  add_test(NAME test_count COMMAND bash ${PROJECT_SOURCE_DIR}/tests/support/test_count.sh $<TARGET_FILE:wearstep_tests>
           ${CMAKE_BINARY_DIR})
  # The pictures (tools/plots.py, Debian's python3-matplotlib and python3-h5py) on a tiny run.
  add_test(NAME plots COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/test_plots.sh $<TARGET_FILE:wearstep>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(plots PROPERTIES RUN_SERIAL TRUE SKIP_RETURN_CODE 77 ENVIRONMENT "OMP_WAIT_POLICY=passive")
  # The exports read by VTK (the `vtk` module of python3-paraview) and meshio, values against the checkpoint, and the
  # frame check; then ParaView's own readers (pvpython; skipped, exit 77, where it is missing).
  add_test(NAME export_readers COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/io/test_export_readers.py
           $<TARGET_FILE:wearstep> WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(export_readers PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
  add_test(NAME paraview COMMAND bash ${PROJECT_SOURCE_DIR}/tests/io/test_paraview.sh $<TARGET_FILE:wearstep>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(paraview PROPERTIES RUN_SERIAL TRUE SKIP_RETURN_CODE 77 ENVIRONMENT "OMP_WAIT_POLICY=passive")
  # The ensemble workflow (workflow/Snakefile, Debian's snakemake) on the tiny case: dry runs of
  # both targets, a real lifespan and sweep, resuming, and the one-member variant against step.
  add_test(NAME workflow COMMAND bash ${PROJECT_SOURCE_DIR}/tests/workflow/test_workflow.sh $<TARGET_FILE:wearstep>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(workflow PROPERTIES RUN_SERIAL TRUE SKIP_RETURN_CODE 77 ENVIRONMENT "OMP_WAIT_POLICY=passive")
  # The speed-accuracy study tool (tools/study.py) on the tiny plan: binning, errors, chart.
  add_test(NAME study COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/study.py selftest --threads 2
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(study PROPERTIES RUN_SERIAL TRUE
                       ENVIRONMENT "OMP_WAIT_POLICY=passive;WEARSTEP_BIN=$<TARGET_FILE:wearstep>")
endif()
