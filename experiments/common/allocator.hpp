#pragma once
// How every quadsim program has the C library's allocator treat freed memory
// (docs/performance.md §5). Touching a page the process has not used before costs
// several microseconds on the virtual machines these programs run on, so memory that was
// freed is kept for the next allocation instead of being handed back to the system and
// faulted in again: HDF5 allocates and frees its half-megabyte metadata cache for every
// file, the recorder its row buffers for every run.

namespace quadsim::cli {

// The thresholds the programs use: blocks up to this size come from the heap (not from
// a mapping of their own that is unmapped when freed) ...
inline constexpr long kMmapThresholdBytes = 32L << 20;
// ... and the heap is given back to the system only when this much is free at its top.
inline constexpr long kTrimThresholdBytes = 256L << 20;

// Sets both (glibc's mallopt); run_main calls it first. Returns false where the C
// library does not take them, in which case nothing changes.
bool keep_freed_memory();

}  // namespace quadsim::cli
