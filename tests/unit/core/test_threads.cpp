// parallel_min_work_for: the serial-loop threshold follows how idle OpenMP threads wait.
#include "isph/core/threads.hpp"

#include <gtest/gtest.h>

namespace
{

using isph::parallel_min_work_for;

TEST(ParallelMinWork, PollingThreadsShareSmallLoopsSleepingOnesDoNot)
{
    // Polling: nothing set (libgomp's default spin), the scripts' bounded spin, active.
    EXPECT_EQ(parallel_min_work_for(nullptr, nullptr), 2048);
    EXPECT_EQ(parallel_min_work_for(nullptr, "10000"), 2048);
    EXPECT_EQ(parallel_min_work_for("active", nullptr), 2048);
    EXPECT_EQ(parallel_min_work_for(nullptr, "1000"), 2048);
    // A suffixed or symbolic count is libgomp's large spin, not a small number.
    EXPECT_EQ(parallel_min_work_for(nullptr, "300k"), 2048);
    EXPECT_EQ(parallel_min_work_for(nullptr, "infinite"), 2048);
    // Sleeping: passive (any case), or a spin too short to span a loop.
    EXPECT_EQ(parallel_min_work_for("passive", nullptr), 16384);
    EXPECT_EQ(parallel_min_work_for("PASSIVE", "10000"), 16384);
    EXPECT_EQ(parallel_min_work_for(nullptr, "0"), 16384);
    EXPECT_EQ(parallel_min_work_for(nullptr, "999"), 16384);
}

} // namespace
