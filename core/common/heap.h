#pragma once

namespace wq {

// For a process that runs one remesh (the CLI, the benchmarks that time a
// stage as the CLI runs it): the solvers allocate and free blocks of tens of
// MB per factorization and per round, and glibc's default returns them to
// the system and faults them in again. This lets the heap keep them
// (mmap threshold 32 MiB, trim threshold 1 GiB): fandisk at 2000 quads,
// 433K -> 198K page faults, fields 10.0 -> 8.0 s, param 4.4 -> 2.3 s, 33 MB
// more peak RSS. Not for the server, whose workers run job after job.
void keep_freed_heap_memory();

}  // namespace wq
