// Large buffers on transparent huge pages, for the binaries (the CLI and the server).
//
// The first touch of every 4 KiB page is a page fault, and on a virtual machine a fault can cost
// far more than the memory traffic it stands for: on the 2-core benchmark machine 256 MiB took
// 700 ms to touch in 4 KiB pages and 15 ms in 2 MiB pages, so an upload of a 1M-vertex mesh,
// which fills a few hundred MiB of fresh buffers (the file, the parsed arrays, the mesh's
// tables, on the client and again on the server), spent half its time in page faults
// (docs/benchmarks.md, "Upload"). glibc's malloc asks for huge pages on its large mappings when
// its tunable glibc.malloc.hugetlb is 1, and tunables are read only when a process starts, from
// the environment: a binary that wants them re-executes itself once with the tunable added.
#pragma once

namespace geodesic {

// Re-executes the running binary (/proc/self/exe, the same arguments; the process keeps its pid)
// with glibc.malloc.hugetlb=1 added to GLIBC_TUNABLES. It does nothing, and returns, when
// GLIBC_TUNABLES already sets glibc.malloc.hugetlb (whatever the value: the user's choice
// stands), when the kernel's transparent huge pages are off or unknown, when the environment has
// GEODESIC_HUGE_PAGES=0, or when the exec fails; the process then goes on as it is. Call it first
// in main, before any thread starts.
void ReexecWithMallocHugePages(char** argv);

}  // namespace geodesic
