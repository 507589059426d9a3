"""The report's figures from logged runs: the paper's Fig. 6 and Fig. 7, rotor-order vibration spectra, real logs.

Each function takes :class:`~pipeline.run.Run` objects and returns a matplotlib ``Figure``
(Agg backend, never shown); :func:`pipeline.report.toolkit.figure_data_uri` embeds it in a page.
Long logs are thinned for drawing only (:func:`thin`): every number in the report's tables
comes from the full-rate logs.
"""

from __future__ import annotations

import numpy as np

from ..run import Run

__all__ = [
    "CONDITION_COLORS",
    "pyplot",
    "thin",
    "fig6_figure",
    "fig7_figure",
    "order_figure",
    "spectrum_figure",
    "tracking_figure",
]

#: One colour per paper condition, the same in every figure.
CONDITION_COLORS = {"healthy": "k", "1-blade": "C3", "2-blade": "C1", "4-blade": "C2", "8-blade": "C0"}
#: Points drawn per trace at most (a 60 s log at 500 Hz is thinned 10x; the voltages' chatter stays visible).
MAX_POINTS = 3000


def pyplot():
    """matplotlib.pyplot on the Agg backend (figures are drawn to files, never shown)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def thin(run: Run, max_points: int = MAX_POINTS) -> tuple[np.ndarray, slice]:
    """Time [s] (K,) and the row slice that keeps at most ``max_points`` evenly spaced samples of ``run``."""
    step = max(1, int(np.ceil(len(run.t) / max_points)))
    sl = slice(None, None, step)
    return run.t[sl], sl


def fig6_figure(runs: dict):
    """The paper's Fig. 6: pitch and yaw tracking and both motor voltages, one column per condition.

    Parameters
    ----------
    runs : dict of str -> Run
        Condition name (``healthy``, ``1-blade``, ...) -> its closed-loop run (needs the state,
        reference and command signals).
    """
    plt = pyplot()
    names = list(runs)
    fig, ax = plt.subplots(4, len(names), figsize=(3.0 * len(names), 8.0), sharex=True, sharey="row", squeeze=False)
    rows = (("pitch", "pitch [deg]"), ("yaw", "yaw [deg]"), ("voltage0", "motor0 [V]"), ("voltage1", "motor1 [V]"))
    for j, name in enumerate(names):
        run = runs[name]
        t, sl = thin(run)
        color = CONDITION_COLORS.get(name, "C4")
        for i, (sig, label) in enumerate(rows):
            a = ax[i, j]
            if i < 2:
                if run.has(f"{sig}_ref"):
                    a.plot(t, np.rad2deg(run.data[f"{sig}_ref"].to_numpy()[sl]), color="0.5", lw=0.8, label="reference")
                a.plot(t, np.rad2deg(run.data[sig].to_numpy()[sl]), color=color, lw=0.9, label="measured")
            else:
                a.plot(t, run.data[sig].to_numpy()[sl], color=color, lw=0.4, label="command")
            a.grid(alpha=0.3)
            if j == 0:
                a.set_ylabel(label)
        ax[0, j].set_title(name, fontsize=10)
        ax[-1, j].set_xlabel("time [s]")
    ax[0, 0].legend(fontsize=7, loc="lower left")
    ax[2, 0].legend(fontsize=7, loc="lower left")
    fig.suptitle("Fig. 6 analogue: tracking of the ±20° pitch / ±45° yaw square waves and the motor voltages")
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.07, top=0.92, wspace=0.08, hspace=0.12)  # no layout pass
    return fig


def fig7_figure(off: Run, on: Run, gamma, onset: float):
    """The paper's Fig. 7: both rotors' estimates, pitch and yaw tracking, the commands, without / with accommodation.

    Parameters
    ----------
    off, on : Run
        The same faulty run without and with accommodation; both logged ``gamma0``, ``gamma1``.
    gamma : (float, float)
        Injected loss of effectiveness per motor.
    onset : float
        Fault start [s].
    """
    plt = pyplot()
    t, sl = thin(on)
    col = lambda run, name: run.data[name].to_numpy()[sl]  # noqa: E731
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    truth = np.where(t >= onset, 1.0, 0.0)
    for m, (name, c) in enumerate((("front rotor (motor0)", "C0"), ("back rotor (motor1)", "C1"))):
        ax[0].plot(
            t, col(off, f"gamma{m}"), color=c, lw=0.6, alpha=0.5, label=f"estimate without accommodation, {name}"
        )
        ax[0].plot(t, col(on, f"gamma{m}"), color=c, lw=1.0, label=f"estimate with accommodation, {name}")
        ax[0].plot(t, gamma[m] * truth, color=c, ls="--", lw=0.8, label=f"injected, {name}")
    ax[0].set_ylabel("loss of effectiveness γ̂")
    ax[0].set_ylim(-0.05, 1.05)
    for k, axis in enumerate(("pitch", "yaw"), start=1):
        ax[k].plot(t, np.rad2deg(col(on, f"{axis}_ref")), color="k", lw=0.8, label="reference")
        ax[k].plot(t, np.rad2deg(col(off, axis)), color="C3", label="without accommodation")
        ax[k].plot(t, np.rad2deg(col(on, axis)), color="C2", label="with accommodation")
        ax[k].set_ylabel(f"{axis} [deg]")
    for m, (c_off, c_on) in enumerate((("C3", "C2"), ("C1", "C0"))):
        ax[3].plot(t, col(off, f"voltage{m}"), color=c_off, lw=0.5, label=f"motor{m} voltage without accommodation")
        ax[3].plot(t, col(on, f"voltage{m}"), color=c_on, lw=0.5, label=f"motor{m} voltage with accommodation")
    ax[3].set_ylabel("command [V]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.axvline(onset, color="0.6", lw=0.8, label=f"fault onset ({onset:g} s)")
        a.legend(fontsize=6.5, loc="upper left", ncol=2)
        a.grid(alpha=0.3)
    fig.suptitle(
        f"Fig. 7: fault estimation and accommodation, Γ = [{gamma[0]:g}, {gamma[1]:g}] at {onset:g} s "
        f"({on.meta.model} model, {on.meta.controller})",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def _accel_order_spectrum(run: Run, m: int):
    """Orders and root-sum-square accelerometer amplitude [m/s^2] against rotor ``m``'s angle (empty if not logged)."""
    from ..features.vibration import order_spectrum

    chans = [c for c in ("accel_x", "accel_y", "accel_z") if run.has(c)]
    if not run.has(f"angle{m}") or not chans:
        return np.zeros(0), np.zeros(0)
    ang = run.data[f"angle{m}"].to_numpy(dtype=float)
    fs = float(run.meta.sample_rate)
    spectra = [order_spectrum(ang, run.data[c].to_numpy(dtype=float), fs=fs) for c in chans]
    k = min(len(o) for o, _ in spectra)
    if k == 0:
        return np.zeros(0), np.zeros(0)
    return spectra[0][0][:k], np.sqrt(sum(a[:k] ** 2 for _, a in spectra))


def spectrum_figure(runs: dict, fmax: float = 80.0):
    """Plain accelerometer spectrum against frequency [Hz] (Welch, root sum over the axes), one line per condition.

    The counterpart of :func:`order_figure`: the rotor speed wanders with the command, so in hertz the
    1P line of a broken blade smears over tens of hertz; against rotor order it stays one line.
    """
    from scipy.signal import welch

    plt = pyplot()
    fig, a = plt.subplots(figsize=(11, 3.4))
    for name, run in runs.items():
        chans = [c for c in ("accel_x", "accel_y", "accel_z") if run.has(c)]
        if not chans:
            continue
        fs = float(run.meta.sample_rate)
        psd = 0.0
        for c in chans:
            f, p = welch(run.data[c].to_numpy(dtype=float), fs=fs, nperseg=min(4096, len(run.t)))
            psd = psd + p
        keep = (f >= 1.0) & (f <= fmax)
        a.semilogy(f[keep], np.sqrt(psd[keep]), color=CONDITION_COLORS.get(name, "C4"), lw=0.9, label=name)
    a.set_xlabel("frequency [Hz]")
    a.set_ylabel("accelerometer ASD [m/s² /√Hz]")
    a.set_title("accelerometer spectrum in hertz: the 1P lines smear with the rotor speed", fontsize=10)
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8, ncol=5)
    fig.tight_layout()
    return fig


def order_figure(runs: dict):
    """Accelerometer amplitude against rotor order, one panel per rotor, one line per condition.

    A rotor with an asymmetric set of broken blades (one blade; one per rotor in the 2-blade
    case) shows a line at order 1 (1P); symmetric sets (2 or 4 evenly spaced per rotor) and the
    healthy rotor do not. Conditions without rotor angles or IMU are left out.
    """
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
    for m in range(2):
        for name, run in runs.items():
            o, a = _accel_order_spectrum(run, m)
            if o.size:
                keep = (o > 0.2) & (o <= 4.0)
                ax[m].semilogy(o[keep], a[keep], color=CONDITION_COLORS.get(name, "C4"), lw=0.9, label=name)
        ax[m].axvline(1.0, color="0.6", lw=0.8, ls="--")
        ax[m].set_title(f"rotor {m} ({'front' if m == 0 else 'back'}): accelerometer vs rotor{m} order", fontsize=10)
        ax[m].set_xlabel(f"order (cycles per revolution of rotor {m})")
        ax[m].grid(alpha=0.3, which="both")
    ax[0].set_ylabel("amplitude [m/s²]")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    return fig


def tracking_figure(run: Run, title: str):
    """One logged run: pitch and yaw (with references where logged) and both voltages, for a real log."""
    plt = pyplot()
    t, sl = thin(run)
    fig, ax = plt.subplots(3, 1, figsize=(9, 5.5), sharex=True)
    for axis, c in (("pitch", "C0"), ("yaw", "C1")):
        if run.has(f"{axis}_ref"):
            ax[0].plot(t, np.rad2deg(run.data[f"{axis}_ref"].to_numpy()[sl]), color=c, ls="--", lw=0.8,
                       label=f"{axis} reference")  # fmt: skip
        ax[0].plot(t, np.rad2deg(run.data[axis].to_numpy()[sl]), color=c, lw=0.9, label=axis)
    ax[0].set_ylabel("angle [deg]")
    for m in range(2):
        ax[1 + m].plot(t, run.data[f"voltage{m}"].to_numpy()[sl], color=f"C{2 + m}", lw=0.5)
        ax[1 + m].set_ylabel(f"voltage{m} [V]")
    ax[-1].set_xlabel("time [s]")
    ax[0].legend(fontsize=7, loc="upper right")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
