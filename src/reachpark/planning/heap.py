"""The binary min-heap of the Hybrid A* search (numba kernels, ties broken by node id)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "heap_pop",
    "heap_push",
]


@njit(cache=True)
def heap_push(hf: NDArray[np.float64], hid: NDArray[np.int64], size: int, f: float, i: int) -> int:
    """Push ``(f, i)`` on a binary min-heap (ties broken by ``i``); return the new size."""
    j = size
    hf[j] = f
    hid[j] = i
    while j > 0:
        p = (j - 1) // 2
        if hf[p] < hf[j] or (hf[p] == hf[j] and hid[p] < hid[j]):
            break
        hf[p], hf[j] = hf[j], hf[p]
        hid[p], hid[j] = hid[j], hid[p]
        j = p
    return size + 1


@njit(cache=True)
def heap_pop(hf: NDArray[np.float64], hid: NDArray[np.int64], size: int) -> tuple[int, int]:
    """Pop the smallest entry; return ``(node, new size)``."""
    top = hid[0]
    size -= 1
    if size > 0:
        hf[0] = hf[size]
        hid[0] = hid[size]
        j = 0
        while True:
            a = 2 * j + 1
            if a >= size:
                break
            b = a + 1
            c = a
            if b < size and (hf[b] < hf[a] or (hf[b] == hf[a] and hid[b] < hid[a])):
                c = b
            if hf[c] < hf[j] or (hf[c] == hf[j] and hid[c] < hid[j]):
                hf[c], hf[j] = hf[j], hf[c]
                hid[c], hid[j] = hid[j], hid[c]
                j = c
            else:
                break
    return top, size
