#include "experiments/common/allocator.hpp"

#include <cstdlib>  // brings in the C library's headers, which define __GLIBC__

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace quadsim::cli {

bool keep_freed_memory() {
#if defined(__GLIBC__)
  // Setting either threshold also turns off glibc's own adjustment of them, which raises
  // the mmap threshold only after a mapped block has been freed once.
  return mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMmapThresholdBytes)) == 1 &&
         mallopt(M_TRIM_THRESHOLD, static_cast<int>(kTrimThresholdBytes)) == 1;
#else
  return false;
#endif
}

}  // namespace quadsim::cli
