#include "quadsim/experiments/common/allocator.hpp"

#include <cstdlib>  // brings in the C library's headers, which define __GLIBC__

#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <cstdint>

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

bool prefault_heap(std::size_t bytes) {
#if defined(__GLIBC__) && defined(MADV_POPULATE_WRITE)
  if (bytes == 0) return true;
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  void* block = std::malloc(bytes);
  if (block == nullptr) return false;
  // The whole pages inside the block.
  const auto first = (reinterpret_cast<std::uintptr_t>(block) + page - 1) & ~(page - 1);
  const auto last = (reinterpret_cast<std::uintptr_t>(block) + bytes) & ~(page - 1);
  const bool populated =
      last > first && ::madvise(reinterpret_cast<void*>(first), last - first, MADV_POPULATE_WRITE) == 0;
  std::free(block);
  return populated;
#else
  (void)bytes;
  return false;
#endif
}

}  // namespace quadsim::cli
