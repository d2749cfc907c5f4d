"""The two unnormalised DCTs the gradient's smoother needs, on NumPy's FFT.

``scipy.fft`` costs about 0.2 s to import, a tenth of a fresh process's first open match
(issue 27); these are the same transforms as ``scipy.fft.dct(x, type=2)`` and
``dct(x, type=3)`` (``norm=None``), by Makhoul's reordering into one complex FFT of the
same length, O(K log K).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["dct2", "dct3"]


@lru_cache(maxsize=16)
def _twiddles(k: int) -> tuple[np.ndarray, np.ndarray]:
    """``2 exp(−iπm/2K)`` and ``K exp(iπm/2K)``, m < K (the smoother calls one K often)."""
    m = np.arange(k)
    return 2.0 * np.exp(-0.5j * np.pi * m / k), k * np.exp(0.5j * np.pi * m / k)


def dct2(x: np.ndarray) -> np.ndarray:
    """``y[k] = 2 Σ_n x[n] cos(π k (2n + 1) / 2K)``, ``x`` (K,) → ``y`` (K,)."""
    x = np.asarray(x, dtype=float)
    k = len(x)
    v = np.empty(k)
    half = (k + 1) // 2
    v[:half] = x[0::2]
    v[half:] = x[1::2][::-1]
    return np.real(_twiddles(k)[0] * np.fft.fft(v))


def dct3(y: np.ndarray) -> np.ndarray:
    """``x[n] = y[0] + 2 Σ_{k ≥ 1} y[k] cos(π k (2n + 1) / 2K)``, ``y`` (K,) → ``x`` (K,).

    ``dct3(dct2(x)) == 2K x``: the inverse of :func:`dct2` up to that factor.
    """
    y = np.asarray(y, dtype=float)
    k = len(y)
    z = y.astype(complex)
    z[1:] -= 1j * y[:0:-1]                          # y[j] − i y[K − j], with y[K] = 0
    v = np.real(np.fft.ifft(_twiddles(k)[1] * z))
    x = np.empty(k)
    half = (k + 1) // 2
    x[0::2] = v[:half]
    x[1::2] = v[half:][::-1]
    return x
