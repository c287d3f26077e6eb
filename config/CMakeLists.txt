# The configuration layer (docs/configuration.md): the scenario's keys read from and
# written to TOML, HDF5 attributes and (python/) Python objects, the table components'
# files, sweep specifications. Between the engine and the front ends; no signals, no exit.
quadsim_library(config value.cpp toml.cpp attributes.cpp tables.cpp sweep.cpp)
target_link_libraries(quadsim_config PUBLIC quadsim::engine quadsim::io PRIVATE ${QUADSIM_FMT})
if(QUADSIM_STATIC_RUNTIME_ACTIVE)
  # toml++'s parser is compiled once, here (TOML_HEADER_ONLY=0 for every user of its
  # headers), instead of being loaded from libtomlplusplus.so, which needs the shared
  # libstdc++ (docs/performance.md §5).
  target_sources(quadsim_config PRIVATE toml_implementation.cpp)
  target_compile_definitions(quadsim_config PUBLIC TOML_HEADER_ONLY=0)
else()
  # Sanitizer and fuzzing builds keep Debian's release build of the library: its parser
  # reaches points it marks unreachable on some invalid input, which an instrumented copy
  # of it would report as undefined behaviour of ours.
  target_link_libraries(quadsim_config PUBLIC tomlplusplus::tomlplusplus)
endif()
quadsim_install_headers(config)
