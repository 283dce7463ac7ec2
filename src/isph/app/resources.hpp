// app: what the machine offers a run (memory now available to this process).
#pragma once

#include <optional>
#include <string>

namespace isph::app
{

/// Memory this process can still use, in bytes: the smallest of the kernel's MemAvailable
/// (/proc/meminfo), the room left under a cgroup limit (v2 memory.max, v1
/// memory.limit_in_bytes) and the room left under an address-space limit (ulimit -v, less the
/// process's VmSize). Empty when none can be read (not Linux).
std::optional<double> available_memory_bytes();

/// A failed allocation anywhere (also inside an OpenMP region) prints a message naming the
/// address-space limit, if any, and exits with status 4 (docs/running.md).
void install_out_of_memory_handler();

/// Makes the C allocator keep freed memory for reuse instead of handing it back to the kernel
/// (glibc: no mmap for large blocks, no trimming of the heap). Every time step rebuilds the
/// neighbour lists, the PPE matrix's AMG hierarchy and the Krylov vectors; with glibc's defaults
/// each block above 32 MB is a fresh mmap whose pages the kernel must fault in and zero on
/// every step (docs/running.md, "Memory pages", gives what it saves). Call first in main(); no
/// effect with other C libraries or under AddressSanitizer (its own allocator).
void keep_freed_memory_in_process();

/// The choice a Linux sysfs switch shows in brackets: "always [madvise] never" -> "madvise"
/// ("" if there is none).
std::string bracketed_choice(const std::string& text);

/// The kernel's transparent-huge-page mode ("always", "madvise", "never"; "unknown" if
/// /sys/kernel/mm/transparent_hugepage/enabled cannot be read). With "madvise", glibc's allocator
/// uses 2 MB pages only with GLIBC_TUNABLES=glibc.malloc.hugetlb=1 (docs/running.md).
std::string transparent_huge_pages_mode();

/// Bytes as "1.23 GB" / "456.7 MB".
std::string format_bytes(double bytes);

} // namespace isph::app
