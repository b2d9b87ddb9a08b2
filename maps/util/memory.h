// The process's resident memory, from /proc/self/status (Linux): what
// vloc-map build --max-memory-mb bounds and reports.
#ifndef VLOC_MAPS_UTIL_MEMORY_H_
#define VLOC_MAPS_UTIL_MEMORY_H_

#include <cstddef>

namespace vloc {

// VmRSS and VmHWM (the peak since the process started) in KiB; 0 where
// /proc/self/status cannot be read.
size_t ResidentKb();
size_t PeakResidentKb();
// Restarts VmHWM at the current VmRSS (writes 5 to /proc/self/clear_refs,
// Linux 4.0 and later), so that a stage's own peak can be read at its end.
// Returns false where that is not possible; VmHWM then keeps the process's peak.
bool ResetPeakResident();

// Hands memory the allocator keeps after frees back to the system (glibc's
// malloc_trim; nothing elsewhere): a build under --max-memory-mb calls it at
// each stage's end, so that the next stage's peak does not sit on top.
void ReleaseFreedMemory();

// Frees a container's storage. `v = {}` does not: for std::vector it is the
// initializer-list assignment, which empties it and keeps its capacity.
template <typename Container>
void FreeStorage(Container* v) {
  Container().swap(*v);
}

}  // namespace vloc

#endif  // VLOC_MAPS_UTIL_MEMORY_H_
