#pragma once
// How every quadsim program has the C library's allocator treat freed memory
// (docs/performance.md §5). Touching a page the process has not used before costs
// several microseconds on the virtual machines these programs run on, so memory that was
// freed is kept for the next allocation instead of being handed back to the system and
// faulted in again: HDF5 allocates and frees its half-megabyte metadata cache for every
// file, the recorder its row buffers for every run.

#include <cstddef>

namespace quadsim::cli {

// The thresholds the programs use: blocks up to this size come from the heap (not from
// a mapping of their own that is unmapped when freed) ...
inline constexpr long kMmapThresholdBytes = 32L << 20;
// ... and the heap is given back to the system only when this much is free at its top.
inline constexpr long kTrimThresholdBytes = 256L << 20;

// Sets both (glibc's mallopt); run_main calls it first. Returns false where the C
// library does not take them, in which case nothing changes.
bool keep_freed_memory();

// How much of the heap the programs make present up front (after keep_freed_memory):
// a simulate process allocates about this much, page by page.
inline constexpr std::size_t kPrefaultBytes = 2u << 20;

// Grows the heap by `bytes` and makes those pages present in one system call
// (madvise MADV_POPULATE_WRITE, Linux 5.14 and later), then frees them to the heap, where
// keep_freed_memory keeps them for the allocations to come: one call instead of a page
// fault for each page, which on these machines costs about half as much in all. Returns
// false (and changes nothing but the heap's size) where the kernel or C library cannot.
bool prefault_heap(std::size_t bytes);

}  // namespace quadsim::cli
