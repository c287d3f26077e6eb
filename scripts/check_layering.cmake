# Fails (exit code 1, one line per violation) when a source file includes a header of a
# folder its layer may not use, or when HDF5 is included outside io/ (and the
# reference writer bench/bare_hdf5/).
#   models <- controllers <- engine <- {io, analysis} <- config <- ensemble <- experiments,
#   python (config uses engine and io; ensemble config, analysis, engine and io; fuzz/
#   uses experiments; bench/ uses everything);
#   integrators (and their test problems, integrators/testset) use nothing of ours.
# Our headers are included as "quadsim/<folder>/..."; an include without that prefix is
# a violation too.
# Usage: cmake -DSOURCE_DIR=<repository> -P scripts/check_layering.cmake
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layering: pass -DSOURCE_DIR=<repository>")
endif()

set(allowed_models models)
set(allowed_controllers models controllers)
set(allowed_integrators integrators)
set(allowed_testset integrators testset)
set(allowed_engine models controllers integrators engine)
set(allowed_io models controllers integrators engine io)
set(allowed_analysis models controllers integrators engine analysis)
set(allowed_config models controllers integrators engine io config)
set(allowed_ensemble models controllers integrators engine io analysis config ensemble)
set(allowed_experiments models controllers integrators testset engine io analysis config ensemble experiments)
set(allowed_python models controllers integrators engine io analysis config ensemble python)
set(allowed_bench models controllers integrators testset engine io analysis config ensemble experiments bench)
set(allowed_fuzz models controllers integrators engine io analysis config ensemble experiments fuzz)
set(layers models controllers integrators testset engine io analysis config ensemble experiments python bench fuzz)

# The layer of a repository-relative path: its first folder, integrators/testset apart.
function(layer_of path out)
  if(path MATCHES "^integrators/testset/")
    set(${out} testset PARENT_SCOPE)
  else()
    string(REGEX REPLACE "/.*" "" first "${path}")
    set(${out} ${first} PARENT_SCOPE)
  endif()
endfunction()

set(violations 0)
foreach(layer IN LISTS layers)
  if(layer STREQUAL "testset")
    set(folder integrators/testset)
  else()
    set(folder ${layer})
  endif()
  file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/${folder}/*.hpp ${SOURCE_DIR}/${folder}/*.cpp
       ${SOURCE_DIR}/${folder}/*.h ${SOURCE_DIR}/${folder}/*.cc)
  foreach(file IN LISTS files)
    layer_of("${file}" file_layer)
    if(NOT file_layer STREQUAL layer)
      continue()
    endif()
    file(STRINGS ${SOURCE_DIR}/${file} includes REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]")
    foreach(line IN LISTS includes)
      if(line MATCHES "#[ \t]*include[ \t]*[\"<]quadsim/([^\">]+)[\">]")
        set(target "${CMAKE_MATCH_1}")
        if(target MATCHES "/")
          layer_of("${target}" target_layer)
          list(FIND layers ${target_layer} known)
          list(FIND allowed_${layer} ${target_layer} ok)
          if(known GREATER_EQUAL 0 AND ok LESS 0)
            message("layering: ${file} (${layer}) includes \"${target}\" (${target_layer})")
            math(EXPR violations "${violations} + 1")
          endif()
        endif()
      endif()
      # Our headers are included by their namespaced path only (CMakeLists.txt).
      if(line MATCHES "#[ \t]*include[ \t]*[\"<]([a-z_]+)/[^\">]+[\">]")
        list(FIND layers ${CMAKE_MATCH_1} bare)
        if(bare GREATER_EQUAL 0)
          message("layering: ${file} (${layer}) includes a header of ours without its quadsim/ prefix: ${line}")
          math(EXPR violations "${violations} + 1")
        endif()
      endif()
      # bench/bare_hdf5/ is the exception: the results layout written with bare HDF5
      # calls, the floor ResultsFile is timed against (docs/performance.md §11).
      if(line MATCHES "include[ \t]*[<\"](hdf5|H5)[^/]*\\.h" AND NOT layer STREQUAL "io"
         AND NOT file MATCHES "^bench/bare_hdf5/")
        message("layering: ${file} (${layer}) includes HDF5; only io/ and bench/bare_hdf5/ may")
        math(EXPR violations "${violations} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()
if(violations GREATER 0)
  message(FATAL_ERROR "check_layering: ${violations} include(s) against the layering")
endif()
