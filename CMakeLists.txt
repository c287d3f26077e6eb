cmake_minimum_required(VERSION 3.22)
project(quadsim VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(QUADSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QUADSIM_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(QUADSIM_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang and libclang-rt)" OFF)
set(QUADSIM_SANITIZE "" CACHE STRING
    "Sanitizers for every target, comma-separated (e.g. address,undefined); the first error halts the program")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The Python module (python/) is built for Debian's /usr/bin/python3, the interpreter
# scripts/install_deps.sh equips with numpy, h5py, matplotlib and pytest (another one
# can be chosen with -DPython_EXECUTABLE=...). Built by default when pybind11 and the
# Python headers are found.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the quadsim module")
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python_FOUND AND pybind11_FOUND)
  set(quadsim_python_default ON)
else()
  set(quadsim_python_default OFF)
endif()
option(QUADSIM_BUILD_PYTHON "Build the pybind11 Python module quadsim (default: ON when pybind11 is found)"
       ${quadsim_python_default})
if(QUADSIM_BUILD_PYTHON AND NOT (Python_FOUND AND pybind11_FOUND))
  message(FATAL_ERROR "QUADSIM_BUILD_PYTHON is ON but pybind11 or the Python headers were not found "
                      "(apt-get install pybind11-dev python3-dev)")
endif()

find_package(SUNDIALS 6 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C HL)  # HL: hdf5_hl, its dimension scales (io/CMakeLists.txt)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
# fmt and toml++ are compiled into the project (fmt header-only, toml++ once, in
# experiments/common/toml_implementation.cpp), so that with QUADSIM_STATIC_RUNTIME a
# program needs no C++ shared library at all (docs/performance.md §5).
if(TARGET fmt::fmt-header-only)
  set(QUADSIM_FMT fmt::fmt-header-only)
else()
  set(QUADSIM_FMT fmt::fmt)
endif()
find_package(Threads REQUIRED)
# Optional: the sweep binary runs across MPI ranks when MPI is found.
find_package(MPI COMPONENTS CXX)

# Executables link HDF5 and SUNDIALS statically where Debian ships their static
# libraries: Debian's shared HDF5 pulls in libcurl, TLS and Kerberos (42 shared libraries
# in all), whose loading and relocation cost a whole simulate process more time than the
# integration. Shared objects (the Python module) keep the shared libraries.
option(QUADSIM_STATIC_DEPENDENCIES "Link HDF5 and SUNDIALS statically into executables when their static libraries exist" ON)
# The libraries to link: static ones for an executable, the shared imported targets for
# anything else. Sets <out> to a generator expression evaluated by the consuming target.
function(quadsim_static_for_executables out static_libraries shared_targets)
  if(QUADSIM_STATIC_DEPENDENCIES AND static_libraries)
    set(is_executable "$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>")
    set(${out} "$<${is_executable}:${static_libraries}>" "$<$<NOT:${is_executable}>:${shared_targets}>" PARENT_SCOPE)
  else()
    set(${out} ${shared_targets} PARENT_SCOPE)
  endif()
endfunction()

# The programs link the C++ runtime (libstdc++, libgcc) statically: loading and relocating
# the shared ones took about 2 ms of a 30 ms simulate process (docs/performance.md §5).
# Not with a sanitizer, whose runtime must see every allocation, nor for a program that
# also loads a shared C++ library (the sweep binary with MPI).
option(QUADSIM_STATIC_RUNTIME "Link the C++ runtime statically into the programs (GCC only)" ON)
set(QUADSIM_STATIC_RUNTIME_ACTIVE OFF)
if(QUADSIM_STATIC_RUNTIME AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT QUADSIM_SANITIZE AND NOT QUADSIM_FUZZ)
  set(QUADSIM_STATIC_RUNTIME_ACTIVE ON)
endif()
function(quadsim_program target)
  if(QUADSIM_STATIC_RUNTIME_ACTIVE)
    target_link_options(${target} PRIVATE -static-libstdc++ -static-libgcc)
  endif()
endfunction()

add_compile_options(-Wall -Wextra -Wpedantic)
# The static libraries also go into the Python module (a shared object) and into the
# installed package, which other projects may link into their own shared libraries.
# Without semantic interposition, -fPIC code inlines and calls like -fPIE code.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-fno-semantic-interposition)
endif()
if(QUADSIM_SANITIZE)
  add_compile_options(-fsanitize=${QUADSIM_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${QUADSIM_SANITIZE})
endif()
if(QUADSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QUADSIM_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  # Everything is instrumented for coverage; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# One static library per folder, each linking only the layers below it
# (models <- controllers <- engine <- {io, analysis} <- experiments; integrators stand
# alone). scripts/check_layering.cmake fails the build when a file includes a header of
# a folder its layer may not use.
# Every header is included by its namespaced path, #include <quadsim/models/...>, in
# the build tree and installed alike, so that a consumer's include path gains one
# folder, quadsim/, and no folder named models/ or io/. In the build tree that folder
# is include/quadsim/, holding one link per source folder (not one link to the whole
# checkout, which would loop through build/ for tools that follow links), made again
# at every configure when it points elsewhere (a moved checkout); installed, each
# library is quadsim::<name> of the package config (cmake/) and its headers keep their
# folder under include/quadsim/.
set(QUADSIM_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/quadsim)
set(QUADSIM_BUILD_INCLUDEDIR ${CMAKE_BINARY_DIR}/include)
if(IS_SYMLINK ${QUADSIM_BUILD_INCLUDEDIR}/quadsim)
  file(REMOVE ${QUADSIM_BUILD_INCLUDEDIR}/quadsim)  # the single link of earlier builds
endif()
file(MAKE_DIRECTORY ${QUADSIM_BUILD_INCLUDEDIR}/quadsim)
foreach(folder models controllers integrators engine io analysis config ensemble experiments python tests fuzz bench)
  set(link ${QUADSIM_BUILD_INCLUDEDIR}/quadsim/${folder})
  if(IS_SYMLINK ${link})
    file(READ_SYMLINK ${link} points_to)
    if(NOT points_to STREQUAL ${PROJECT_SOURCE_DIR}/${folder})
      file(REMOVE ${link})
    endif()
  endif()
  if(NOT IS_SYMLINK ${link})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${link} SYMBOLIC)
  endif()
endforeach()
set(QUADSIM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/quadsim)
set(QUADSIM_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/quadsim)
# How an installed binary finds the installed plot scripts: from its own folder.
file(RELATIVE_PATH QUADSIM_SCRIPTS_FROM_BIN /${CMAKE_INSTALL_BINDIR} /${QUADSIM_INSTALL_DATADIR}/scripts)
function(quadsim_library name)
  add_library(quadsim_${name} STATIC ${ARGN})
  add_library(quadsim::${name} ALIAS quadsim_${name})
  set_target_properties(quadsim_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(quadsim_${name} PUBLIC $<BUILD_INTERFACE:${QUADSIM_BUILD_INCLUDEDIR}>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS quadsim_${name} EXPORT quadsimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()
# The headers of one folder (relative to the project), installed under include/quadsim/.
function(quadsim_install_headers folder)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${folder}/ DESTINATION ${QUADSIM_INSTALL_INCLUDEDIR}/${folder}
          FILES_MATCHING PATTERN "*.hpp")
endfunction()

add_subdirectory(models)
add_subdirectory(controllers)
add_subdirectory(integrators)
add_subdirectory(engine)
add_subdirectory(io)
add_subdirectory(analysis)
add_subdirectory(config)
add_subdirectory(ensemble)
add_subdirectory(experiments)
if(QUADSIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# The CMake package: find_package(quadsim) in another project (docs/python.md §6,
# §9).
install(EXPORT quadsimTargets NAMESPACE quadsim:: DESTINATION ${QUADSIM_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/quadsimConfig.cmake.in ${CMAKE_BINARY_DIR}/quadsimConfig.cmake
  INSTALL_DESTINATION ${QUADSIM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/quadsimConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/quadsimConfig.cmake ${CMAKE_BINARY_DIR}/quadsimConfigVersion.cmake
        DESTINATION ${QUADSIM_INSTALL_CMAKEDIR})
add_subdirectory(fuzz)

add_custom_target(quadsim_layering ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake
  COMMENT "Checking the include layering")

if(QUADSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(QUADSIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
