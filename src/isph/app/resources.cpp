#include "isph/app/resources.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <fmt/format.h>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <sstream>

namespace isph::app
{
namespace
{

/// The first number in a file ("max" or unreadable: empty).
std::optional<double> read_number(const std::string& path)
{
    std::ifstream in(path);
    std::string word;
    if (!(in >> word) || word == "max")
        return std::nullopt;
    try
    {
        return std::stod(word);
    }
    catch (...)
    {
        return std::nullopt;
    }
}

} // namespace

std::optional<double> available_memory_bytes()
{
    std::optional<double> result;
    const auto take = [&](double v)
    {
        if (v > 0)
            result = result ? std::min(*result, v) : v;
    };
    {
        std::ifstream in("/proc/meminfo");
        std::string line;
        while (std::getline(in, line))
            if (line.rfind("MemAvailable:", 0) == 0)
            {
                std::istringstream s(line.substr(13));
                double kb = 0;
                if (s >> kb)
                    take(kb * 1024.0);
            }
    }
    // cgroup v2, then v1: the limit less what the group already uses. A v1 "no limit" is a
    // huge number, which the min() ignores.
    if (const auto limit = read_number("/sys/fs/cgroup/memory.max"))
        take(*limit - read_number("/sys/fs/cgroup/memory.current").value_or(0.0));
    else if (const auto v1 = read_number("/sys/fs/cgroup/memory/memory.limit_in_bytes"))
        take(*v1 - read_number("/sys/fs/cgroup/memory/memory.usage_in_bytes").value_or(0.0));
    // An address-space limit (ulimit -v): the limit less the address space already mapped.
    rlimit as{};
    if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
    {
        std::ifstream status("/proc/self/status");
        std::string line;
        double mapped = 0;
        while (std::getline(status, line))
            if (line.rfind("VmSize:", 0) == 0)
            {
                std::istringstream s(line.substr(7));
                double kb = 0;
                if (s >> kb)
                    mapped = kb * 1024.0;
            }
        take(static_cast<double>(as.rlim_cur) - mapped);
    }
    return result;
}

void install_out_of_memory_handler()
{
    std::set_new_handler(
        []
        {
            // No allocation here: the message is formatted into a static buffer and written
            // with write(2). Exiting from the handler also covers an allocation inside an OpenMP
            // region, from which an exception could not reach main().
            static char message[512];
            rlimit as{};
            const bool limited = ::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY;
            const int n = std::snprintf(
                message, sizeof message,
                "\nisph: error: out of memory: an allocation failed%s%.0f%s; the run stops "
                "(exit 4). The CSV files hold every row up to their last flush; use a coarser "
                "particles.spacing, fewer particles or more memory (isph check prints the "
                "estimate)\n",
                limited ? " under the address-space limit (ulimit -v) of " : "",
                limited ? static_cast<double>(as.rlim_cur) / 1e6 : 0.0, limited ? " MB" : "");
            if (n > 0) [[maybe_unused]]
                const auto w = ::write(2, message, static_cast<std::size_t>(std::min(n, 511)));
            std::_Exit(4);
        });
}

std::string bracketed_choice(const std::string& text)
{
    const auto open = text.find('[');
    const auto close = text.find(']', open == std::string::npos ? 0 : open);
    if (open == std::string::npos || close == std::string::npos || close <= open + 1)
        return "";
    return text.substr(open + 1, close - open - 1);
}

std::string transparent_huge_pages_mode()
{
    std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
    std::string text;
    std::getline(in, text);
    const std::string mode = bracketed_choice(text);
    return mode.empty() ? "unknown" : mode;
}

std::string format_bytes(double bytes)
{
    if (bytes >= 1e9)
        return fmt::format("{:.2f} GB", bytes / 1e9);
    return fmt::format("{:.1f} MB", bytes / 1e6);
}

void keep_freed_memory_in_process()
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_MAX, 0);        // large blocks from the heap, not fresh mappings
    mallopt(M_TRIM_THRESHOLD, -1); // never trim: freed heap memory is kept for the next step
    // One arena for all threads: memory freed by one thread's scratch (neighbour and AMG row
    // buffers) is then reused by the others instead of staying in a per-thread arena, which
    // lowers a 2-thread 3D run's peak resident memory by about a fifth. The time loop allocates
    // only a few large blocks per step, so the shared lock costs nothing measurable.
    mallopt(M_ARENA_MAX, 1);
#endif
}

} // namespace isph::app
