# Sourced by main.sh and test.sh: glibc's allocator asks the kernel for 2 MB pages (transparent
# huge pages, where the kernel offers them "madvise"-only, as Debian's does) unless the user set
# glibc.malloc.hugetlb in GLIBC_TUNABLES. Every page of a run's memory is faulted in and zeroed
# once; with 4 KB pages that took 8 us a page on this machine (2 us per KB of the run's peak),
# serially where a vector is sized. Measured (docs/running.md, "Memory pages"): 3D dam break,
# 1 024 000 particles, 5 steps, 2 threads 35.5 -> 32.2 s, peak RSS +0.1 %; 2D flume at
# dp 0.0025 m, 21 steps, 2 threads 2.15 -> 1.97 s. The results are the same bits.
case ":${GLIBC_TUNABLES:-}:" in
  *:glibc.malloc.hugetlb=*) ;;
  *) export GLIBC_TUNABLES="${GLIBC_TUNABLES:+${GLIBC_TUNABLES}:}glibc.malloc.hugetlb=1" ;;
esac
