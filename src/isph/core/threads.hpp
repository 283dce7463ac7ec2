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
/// - they poll (libgomp's default, or GOMP_SPINCOUNT >= 1000 as the scripts set): 2 048, with
///   which the 2D flume at dp 0.01 m (6 567 PPE rows) runs faster on 2 threads than with 16 384;
/// - they sleep at once (OMP_WAIT_POLICY=passive, or GOMP_SPINCOUNT below 1 000): 16 384. Each
///   fork then wakes a sleeping thread, and 2 048 makes the same flume markedly slower.
/// Beside a busy process the lower threshold makes the flume's loss larger, as it forks more
/// often: docs/running.md ("Threads", where the figures are) tells users to give a run only
/// free cores.
Index parallel_min_work();

/// The threshold for the given environment values (null: not set); parallel_min_work() is this
/// of the process's environment.
Index parallel_min_work_for(const char* omp_wait_policy, const char* gomp_spincount);

} // namespace isph
