"""Zero-phase Butterworth filters, designed once per (kind, order, corner, rate)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def _sos(kind: str, order: int, corner: float, fs: float) -> np.ndarray:
    from scipy.signal import butter

    return butter(order, corner, kind, fs=fs, output="sos")


def zero_phase(x, kind: str, corner: float, fs: float, order: int = 4, axis: int = 0) -> np.ndarray:
    """``x`` through a zero-phase (forward-backward) Butterworth ``kind`` filter (``"lowpass"``, ``"highpass"``)
    of ``order`` at ``corner`` [Hz] for sample rate ``fs`` [Hz], along ``axis``."""
    from scipy.signal import sosfiltfilt

    sos = _sos(kind, int(order), float(corner), float(fs))
    x = np.asarray(x, float)
    n = x.shape[axis] if x.ndim else 0
    # scipy's default edge padding, shortened for a stretch shorter than it (a log of a few samples)
    pad = 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum())))
    if n < 2:
        return x.copy()
    return sosfiltfilt(sos, x, axis=axis, padlen=min(pad, n - 1))
