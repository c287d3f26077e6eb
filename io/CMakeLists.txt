# HDF5 files, the run schema and provenance: the only code that includes HDF5 (besides
# the benchmark's reference writer, bench/bare_hdf5/).
quadsim_library(io hdf5_file.cpp output_lock.cpp output_path.cpp run_schema.cpp provenance.cpp summary_table.cpp)
# HDF5::HDF5 (an imported target, its headers included as system headers) rather than
# library paths, so that the installed package finds HDF5 where the consumer has it.
# Executables get the static HDF5 (with its szip/aec filters; zlib stays shared): see
# QUADSIM_STATIC_DEPENDENCIES in the top-level CMakeLists.txt.
# The dimension scales (H5DS, docs/results_format.md §8) are in HDF5's high-level library,
# hdf5_hl (hdf5::hdf5_hl: find_package(HDF5 COMPONENTS C HL) in the top-level CMakeLists.txt).
set(hdf5_static)
list(GET HDF5_C_LIBRARIES 0 hdf5_shared)
get_filename_component(hdf5_dir ${hdf5_shared} DIRECTORY)
find_library(QUADSIM_HDF5_STATIC NAMES libhdf5.a PATHS ${hdf5_dir} NO_DEFAULT_PATH)
find_library(QUADSIM_HDF5_HL_STATIC NAMES libhdf5_hl.a PATHS ${hdf5_dir} NO_DEFAULT_PATH)
find_library(QUADSIM_SZ_STATIC NAMES libsz.a)
find_library(QUADSIM_AEC_STATIC NAMES libaec.a)
find_package(ZLIB)
if(QUADSIM_HDF5_STATIC AND QUADSIM_HDF5_HL_STATIC AND QUADSIM_SZ_STATIC AND QUADSIM_AEC_STATIC AND ZLIB_FOUND)
  set(hdf5_static ${QUADSIM_HDF5_HL_STATIC} ${QUADSIM_HDF5_STATIC} ${QUADSIM_SZ_STATIC} ${QUADSIM_AEC_STATIC}
                  ZLIB::ZLIB ${CMAKE_DL_LIBS} Threads::Threads m)
endif()
quadsim_static_for_executables(hdf5 "${hdf5_static}" "hdf5::hdf5_hl;HDF5::HDF5")
target_link_libraries(quadsim_io PUBLIC quadsim::engine PRIVATE ${QUADSIM_FMT} ${hdf5})
# The headers and definitions of HDF5 also when the executables link it statically.
target_include_directories(quadsim_io SYSTEM PRIVATE $<TARGET_PROPERTY:HDF5::HDF5,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(quadsim_io PRIVATE $<TARGET_PROPERTY:HDF5::HDF5,INTERFACE_COMPILE_DEFINITIONS>)
quadsim_install_headers(io)

# The git commit goes into every results file: regenerated at every build.
set(QUADSIM_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(quadsim_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUTPUT=${QUADSIM_GENERATED_DIR}/quadsim_git_commit.h -P ${PROJECT_SOURCE_DIR}/scripts/git_commit.cmake
  BYPRODUCTS ${QUADSIM_GENERATED_DIR}/quadsim_git_commit.h
  COMMENT "Recording the git commit")
add_dependencies(quadsim_io quadsim_git_commit)
target_include_directories(quadsim_io PRIVATE ${QUADSIM_GENERATED_DIR})
target_compile_definitions(quadsim_io PRIVATE QUADSIM_VERSION="${PROJECT_VERSION}")
