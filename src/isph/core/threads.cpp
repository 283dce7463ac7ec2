#include "isph/core/threads.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <string>

namespace isph
{

Index parallel_min_work_for(const char* omp_wait_policy, const char* gomp_spincount)
{
    constexpr Index polling = 2048, sleeping = 16384;
    if (omp_wait_policy)
    {
        std::string policy(omp_wait_policy);
        std::transform(policy.begin(), policy.end(), policy.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (policy == "passive")
            return sleeping;
    }
    if (gomp_spincount)
    {
        // libgomp reads a decimal count, optionally with a k/M/G/T suffix, or "infinite".
        char* end = nullptr;
        const double count = std::strtod(gomp_spincount, &end);
        if (end != gomp_spincount && *end == '\0' && count < 1000)
            return sleeping;
    }
    return polling;
}

Index parallel_min_work()
{
    static const Index threshold =
        parallel_min_work_for(std::getenv("OMP_WAIT_POLICY"), std::getenv("GOMP_SPINCOUNT"));
    return threshold;
}

} // namespace isph
