// injective_param/process_settings.hpp — the process-wide settings under which solve() gives the
// same bits on every run and runs fastest, for a program to make at its start (the CLI and the
// examples do).
//
//   apply_process_settings()   call once, early in main(), before other threads start:
//     - a threaded OpenBLAS (libopenblas0-pthread, which Debian prefers to the serial build when
//       both are installed, or libopenblas0-openmp) runs on one thread, whatever
//       OPENBLAS_NUM_THREADS says. CHOLMOD's supernodal factorization (from 5–10k vertices on)
//       runs on the BLAS, and its thread count changes the bits (at 72k vertices, 1 and 2
//       threads gave two different layouts) and, beside solve()'s own threads, the speed: scaling
//       L3 (18k vertices) from a program linking the library, 2 cores, 14.2 and 15.7 s with
//       OpenBLAS's default against 9.5 and 10.0 s with one thread (on a day the machine ran at
//       about half the speed of the benchmark's runs). Any other BLAS is left alone.
//     - glibc's malloc keeps freed memory in the heap and gives every thread the same arena, since
//       every SCAF iteration allocates its Hessian and Cholesky factor anew (hundreds of MB on
//       large meshes). Blocks above 32 MB get their own mapping, unmapped when freed, so each
//       iteration page-faulted its memory in again: at 72k vertices a third of the run (99 s
//       against 71 s, for a peak RSS of 327 against 411 MB). Other threads' arenas are mappings
//       of at most 64 MB, unmapped once empty whatever those settings say: with attempts on two
//       threads (Options::threads) scaling L4 page-faulted 2.4 million times and took 41 s, with
//       one arena 0.17 million and 31 s; small cases lose nothing measurable to the shared
//       arena's lock (three_peaks.fold.1: 8.5 s against 8.2). Nothing happens with another C
//       library.
// solve() does not make these itself: they change how the whole process runs its BLAS and its
// allocator, which is the program's business. A program with needs of its own makes its own
// (README, "Library", lists the equivalent calls and environment variables).
#pragma once

namespace injective_param {

void apply_process_settings();

}  // namespace injective_param
