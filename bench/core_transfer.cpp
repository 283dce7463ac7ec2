// Core-to-core cache-line transfer probe for bench/run (not part of isph or its tests).
//
// Two OpenMP threads, placed as the runs' threads are (not pinned), hand one cache line back
// and forth: thread 0 writes 2k + 1 and waits for 2k + 2, thread 1 waits for 2k + 1 and writes
// 2k + 2. One round trip is two transfers of the line between the threads' caches, so the
// one-way figure is half a round trip. It tells how far apart the two cores are: cores sharing
// a cache hand the line over several times faster than cores far apart (the figures of this
// host: docs/benchmarks.md, "The machine", and docs/running.md, "Threads"), which moves every
// 2-thread figure whose threads share data each step (the smoother's sweeps, the neighbour
// search's permutation).
//
// Usage: core_transfer [round trips] [repetitions]   (defaults 100 000 and 5); needs 2 threads.
// Prints one JSON object: threads, round_trips, repetitions, best/median one-way ns.
//
// Build: g++ -O2 -fopenmp -o core_transfer core_transfer.cpp
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv)
{
    const long trips = argc > 1 ? std::atol(argv[1]) : 100000;
    const int reps = argc > 2 ? std::atoi(argv[2]) : 5;
    if (trips <= 0 || reps <= 0)
    {
        std::fprintf(stderr, "usage: core_transfer [round trips > 0] [repetitions > 0]\n");
        return 2;
    }
    omp_set_num_threads(2);
    alignas(64) static std::atomic<long> line{0};
    std::vector<double> one_way_ns;
    int threads = 0;
    for (int r = 0; r <= reps; ++r) // the first repetition is a warm-up
    {
        line.store(0);
        double seconds = 0;
#pragma omp parallel
        {
#pragma omp single nowait
            threads = omp_get_num_threads();
            if (omp_get_num_threads() == 2)
            {
#pragma omp barrier
                const double t0 = omp_get_wtime();
                if (omp_get_thread_num() == 0)
                {
                    for (long k = 0; k < trips; ++k)
                    {
                        line.store(2 * k + 1, std::memory_order_release);
                        while (line.load(std::memory_order_acquire) != 2 * k + 2)
                        {
                        }
                    }
                    seconds = omp_get_wtime() - t0;
                }
                else
                    for (long k = 0; k < trips; ++k)
                    {
                        while (line.load(std::memory_order_acquire) != 2 * k + 1)
                        {
                        }
                        line.store(2 * k + 2, std::memory_order_release);
                    }
            }
        }
        if (threads != 2)
        {
            std::fprintf(stderr, "core_transfer: got %d threads, needs 2\n", threads);
            return 1;
        }
        if (r > 0)
            one_way_ns.push_back(seconds / static_cast<double>(trips) / 2.0 * 1e9);
    }
    std::sort(one_way_ns.begin(), one_way_ns.end());
    std::printf("{\"threads\": %d, \"round_trips\": %ld, \"repetitions\": %d, "
                "\"best_one_way_ns\": %.4g, \"median_one_way_ns\": %.4g}\n",
                threads, trips, reps, one_way_ns.front(), one_way_ns[one_way_ns.size() / 2]);
    return 0;
}
