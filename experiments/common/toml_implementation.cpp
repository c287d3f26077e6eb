// toml++'s parser, compiled once into quadsim_cli: every other file includes toml++'s
// headers with TOML_HEADER_ONLY=0 (quadsim_cli's public compile definition) and links this,
// the library's documented way of building it into a program instead of loading
// libtomlplusplus.so (docs/performance.md §5).
#define TOML_IMPLEMENTATION
#include <toml++/toml.h>
