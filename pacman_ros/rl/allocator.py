"""Keep the pages a training update frees mapped for the next update, instead of returning them to the kernel.

A K=3 update allocates and frees its temporaries (activations, gradients, bf16 casts) every step, blocks of
up to a few MiB. glibc's malloc maps large blocks afresh and trims the top of its heap back to the kernel once
freed, so the next update touches those pages again: a minor page fault and a zeroed 4 KiB page each, 750-2,070
per update on the 2-core EPYC in bench/bench_allocator.py's learner (0.82x and 0.74x its update time in float32 and
bfloat16 without them). How often it happens depends on what the process allocated before: glibc's threshold
adapts, and pacman-train's own loop faulted about 5 times per update. A fixed mmap threshold and a high trim
threshold keep the pages in every case; it is what PyTorch's CPU tuning guide gets from preloading jemalloc or
tcmalloc, without the preload. The cost: a process keeps its peak heap resident until it exits, which a training
process reaches each update anyway.
"""

from __future__ import annotations

import ctypes
import os
import platform

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters (malloc.h)
MMAP_THRESHOLD = 32 * 1024 * 1024  # glibc's upper bound for it on 64-bit: larger blocks (a replay buffer) map
TRIM_THRESHOLD = 1024 * 1024 * 1024  # keep up to 1 GiB of free heap top
USER_SETTINGS = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")  # glibc's own variables: the user's choice


def retain_freed_memory() -> bool:
    """Set both thresholds for this process; False where libc is not glibc or the user set either variable."""
    if platform.libc_ver()[0] != "glibc" or any(name in os.environ for name in USER_SETTINGS):
        return False
    libc = ctypes.CDLL(None)
    return bool(libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
