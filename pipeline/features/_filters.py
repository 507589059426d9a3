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

    return sosfiltfilt(_sos(kind, int(order), float(corner), float(fs)), np.asarray(x, float), axis=axis)
