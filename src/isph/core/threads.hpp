// core: the size below which a loop runs on the calling thread rather than the OpenMP team.
#pragma once

#include "isph/core/types.hpp"

namespace isph
{

/// Loops touching fewer entries than this run on the calling thread only: below it, starting
/// the OpenMP team and handing the data between the cores' caches costs more than the loop.
/// Serial and parallel runs give the same bits (every loop guarded by it is element- or row-wise,
/// or sums fixed blocks). The threshold depends on how idle threads wait, read once from the
/// environment:
/// - they poll (libgomp's default, or GOMP_SPINCOUNT >= 1000 as the scripts set): 2 048. The 2D
///   flume at dp 0.01 m (6 567 PPE rows) ran 1-10 % faster on 2 threads than with 16 384, its
///   neighbour search 0.078 against 0.093-0.108 s; the headline 0.4-1.8 % (docs/benchmarks.md,
///   session 16);
/// - they sleep at once (OMP_WAIT_POLICY=passive, or GOMP_SPINCOUNT below 1 000): 16 384. Each
///   fork then wakes a sleeping thread (5-50 us), and 2 048 made the same flume run 50 % slower.
/// Beside a busy process the lower threshold doubled the flume's loss (6.4 against 3.2 s, one
/// thread 1.0 s): docs/running.md tells users to give a run only free cores.
Index parallel_min_work();

/// The threshold for the given environment values (null: not set); parallel_min_work() is this
/// of the process's environment.
Index parallel_min_work_for(const char* omp_wait_policy, const char* gomp_spincount);

} // namespace isph
