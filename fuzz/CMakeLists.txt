# Fuzzing (docs/testing.md §4). The harness is plain code, built in every build: the
# regression test loads every input of fuzz/regressions/ through it. The libFuzzer
# targets need clang and libclang-rt (-DQUADSIM_FUZZ=ON, scripts/fuzz.sh).
quadsim_library(fuzz_harness config_input.cpp sweep_input.cpp)
target_link_libraries(quadsim_fuzz_harness PUBLIC quadsim::cli)

if(QUADSIM_FUZZ)
  foreach(target config sweep)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE quadsim::fuzz_harness)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
