// toml++'s parser, compiled once into quadsim_cli: every other file includes toml++'s
// headers with TOML_HEADER_ONLY=0 (quadsim_cli's public compile definition) and links this,
// the library's documented way of building it into a program instead of loading
// libtomlplusplus.so (docs/performance.md §5).
//
// Its internal assertions are off, as in Debian's release build of the library, also in
// builds without NDEBUG (Debug): toml++ 3.3 asserts that a table header's
// key starts with a key character before the parser reports the syntax error for one that
// does not ("[@x]"), so the assertion would abort on input the parser rejects cleanly
// (fuzz/regressions/config/table_header_key_start.refused).
#define TOML_ASSERT(expr) static_cast<void>(0)
#define TOML_IMPLEMENTATION
#include <toml++/toml.h>
