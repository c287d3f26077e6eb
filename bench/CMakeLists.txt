# The floor of writing a results file (bench/bare_hdf5/): the layout written with bare
# HDF5 calls, the reference BM_PaperScenarioOutput/hdf5 is measured against.
add_library(quadsim_bare_hdf5 STATIC bare_hdf5/bare_hdf5_writer.cpp)
target_include_directories(quadsim_bare_hdf5 PUBLIC ${QUADSIM_BUILD_INCLUDEDIR})
target_include_directories(quadsim_bare_hdf5 SYSTEM PUBLIC $<TARGET_PROPERTY:HDF5::HDF5,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(quadsim_bare_hdf5 PUBLIC $<TARGET_PROPERTY:HDF5::HDF5,INTERFACE_COMPILE_DEFINITIONS>)
target_link_libraries(quadsim_bare_hdf5 PUBLIC quadsim::io)

add_executable(quadsim_bench bench_closed_loop.cpp)
target_link_libraries(quadsim_bench PRIVATE quadsim_bare_hdf5 quadsim::cli benchmark::benchmark)
# BM_Mission loads the shipped missions from the source tree.
target_compile_definitions(quadsim_bench PRIVATE QUADSIM_CONFIGS_DIR="${PROJECT_SOURCE_DIR}/experiments/configs")

# The paper scenario's closed loop written by hand (bench/handwritten/): the reference
# the engine's speed is measured against. Nothing of the engine, the same Boost.Odeint
# and the same SUNDIALS libraries as the integrators (static in executables), compiled
# with the build type's flags (Release: -O3, no -march).
set(handwritten_sundials_static)
if(TARGET SUNDIALS::cvode_static AND TARGET SUNDIALS::nvecserial_static AND TARGET SUNDIALS::sunmatrixdense_static
   AND TARGET SUNDIALS::sunlinsoldense_static)
  set(handwritten_sundials_static SUNDIALS::cvode_static SUNDIALS::nvecserial_static SUNDIALS::sunmatrixdense_static
                                  SUNDIALS::sunlinsoldense_static)
endif()
add_library(quadsim_handwritten STATIC handwritten/handwritten_loop.cpp)
target_include_directories(quadsim_handwritten PUBLIC ${QUADSIM_BUILD_INCLUDEDIR})
quadsim_static_for_executables(handwritten_sundials "${handwritten_sundials_static}"
  "SUNDIALS::cvode_shared;SUNDIALS::nvecserial_shared;SUNDIALS::sunmatrixdense_shared;SUNDIALS::sunlinsoldense_shared")
target_link_libraries(quadsim_handwritten PRIVATE Boost::headers PUBLIC ${handwritten_sundials})
add_executable(quadsim_bench_handwritten handwritten/bench_handwritten.cpp)
target_link_libraries(quadsim_bench_handwritten PRIVATE quadsim_handwritten benchmark::benchmark)

# The two compute the same thing (HandwrittenLoop.*).
if(QUADSIM_BUILD_TESTS)
  include(GoogleTest)
  add_executable(test_handwritten_agreement handwritten/test_handwritten_agreement.cpp)
  target_link_libraries(test_handwritten_agreement PRIVATE quadsim_handwritten quadsim::engine GTest::gtest_main)
  gtest_discover_tests(test_handwritten_agreement DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
  add_executable(test_bare_hdf5_writer bare_hdf5/test_bare_hdf5_writer.cpp)
  target_link_libraries(test_bare_hdf5_writer PRIVATE quadsim_bare_hdf5 quadsim::cli GTest::gtest_main)
  gtest_discover_tests(test_bare_hdf5_writer DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()

# What the first touch of a page of memory costs (docs/performance.md §5).
add_executable(quadsim_page_touch page_touch.cpp)
