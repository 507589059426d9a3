"""Rebuild the sample logs of this folder (they are committed; this script says how they were made).

    python data/samples/make_samples.py [--real ../shared/real] [--out FOLDER]

* ``rig_run1.mat``, ``rig_run2.mat``, ``rig_run3.mat`` -- one simulated rig (the hardware plant with
  the constants of :data:`RIG`, not the defaults) under Quanser's PD lab controller, 16 s each at
  500 Hz, written in Quanser's 2-DOF PD layout: a 7 x N matrix ``data``, rows t, Vp, pitch_ref,
  pitch, Vy, yaw_ref, yaw (s, V, rad), as Quanser's Simulink model logs it; the angles in encoder
  counts (the plant's), the voltages to 1 mV (which keeps the files small). Run 1: square-wave
  references; run 2: random steps; run 3 (for validation): a sine. The references switch every
  2.5 s (pitch) and 4 s (yaw), not every 10 and 12.5 s as Quanser's lab does: a 16 s log then
  holds several steps on each axis, in its training and in its held-out half.
* ``lab_logger.csv`` -- a simulated run as a lab's own logger might write it: milliseconds,
  degrees, volts (``t_ms, pitch_deg, yaw_deg, u_front, u_back``), 10 s at 500 Hz; motor0 loses
  50 % of its effectiveness at 5 s (loss of effectiveness, ``gamma`` 0.5,0).
* ``quanser_pd_2dof.mat`` -- the first 20 s of Quanser's own healthy closed-loop Aero 2 log
  (``DataPDControlRef.mat``, BSD 3-Clause, see ``LICENSE-Quanser.txt``), cut from the copy in
  ``--real``, its values untouched; skipped when that folder is absent.

Sizes: about 0.9 MB in all (the sample folder is in git, so it stays small).
Deterministic: the same code gives the same files.
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import numpy as np
import scipy.io as sio

from aero2sim.params import HardwareParams
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
from pipeline.run import runs_from_simulation

HERE = Path(__file__).resolve().parent
#: The sample rig: constants off the defaults, for ``aero2 calibrate`` to find.
RIG = {"Kpp": 0.0029, "Ksp": 0.0086, "Dp": 0.0026, "Kyy": 0.0066, "coulomb_yaw": 2.0e-4, "Jr": 2.0e-5}
DURATION = 16.0
PITCH_HALF, YAW_HALF = 2.5, 4.0
LAB_DURATION, LAB_ONSET = 10.0, 5.0
QUANSER_ROWS = ("voltage0", "pitch_ref", "pitch", "voltage1", "yaw_ref", "yaw")


def rig_runs() -> list:
    params = HardwareParams().replace(**RIG)
    scs = [
        Scenario(
            duration=DURATION, reference=ref, pitch_half=PITCH_HALF, yaw_half=YAW_HALF, seed=seed, name=f"rig_run{i}"
        )
        for i, (ref, seed) in enumerate((("square", 1), ("steps", 2), ("sine", 3)), start=1)
    ]
    return runs_from_simulation(simulate(scs, model="hardware", controller="pd", params=params))


def savemat(path: Path, name: str, matrix: np.ndarray) -> None:
    """A compressed MATLAB v5 file of one matrix, with a fixed header text (scipy writes the time there)."""
    buf = io.BytesIO()
    sio.savemat(buf, {name: matrix}, do_compression=True)
    raw = bytearray(buf.getvalue())
    raw[:116] = b"MATLAB 5.0 MAT-file, written by aero2-fdd data/samples/make_samples.py".ljust(116)
    path.write_bytes(bytes(raw))


def write_quanser_mat(run, path: Path) -> None:
    rows = [run.t] + [run.data[c].to_numpy() for c in QUANSER_ROWS]
    rows[1], rows[4] = np.round(rows[1], 3), np.round(rows[4], 3)  # voltages to 1 mV, as the CSV has them
    savemat(path, "data", np.vstack(rows))


def lab_logger_csv(path: Path) -> None:
    sc = Scenario(duration=LAB_DURATION, gamma=(0.5, 0.0), onset=LAB_ONSET, seed=4, name="lab_logger")
    (run,) = runs_from_simulation(simulate([sc], model="hardware"))
    lines = ["t_ms,pitch_deg,yaw_deg,u_front,u_back"]
    deg = run.data[["pitch", "yaw"]].to_numpy() * 180.0 / np.pi
    v = run.data[["voltage0", "voltage1"]].to_numpy()
    for t, (p, y), (u0, u1) in zip(run.t, deg, v):
        lines.append(f"{t * 1e3:.0f},{p:.4f},{y:.4f},{u0:.3f},{u1:.3f}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def quanser_cut(real: Path, path: Path, seconds: float = 20.0) -> bool:
    src = real / "DataPDControlRef.mat"
    if not src.is_file():
        return False
    X = sio.loadmat(src)["DataPDControl"]
    keep = X[0] <= X[0, 0] + seconds + 1e-9
    savemat(path, "DataPDControl", X[:, keep])
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    beside = [q / "shared" / "real" for q in HERE.parents[2:5]]  # ../shared/real beside the project
    default = next((q for q in beside if q.is_dir()), beside[0])
    ap.add_argument("--out", type=Path, default=HERE, help="folder to write to (default this one)")
    ap.add_argument("--real", type=Path, default=default, help=f"folder of real logs (default {default})")
    args = ap.parse_args()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    for run in rig_runs():
        write_quanser_mat(run, out / f"{run.meta.scenario}.mat")
    lab_logger_csv(out / "lab_logger.csv")
    if not quanser_cut(args.real, out / "quanser_pd_2dof.mat"):
        print(f"{args.real}/DataPDControlRef.mat not found: quanser_pd_2dof.mat left as it is")
    for p in sorted(out.glob("*.mat")) + [out / "lab_logger.csv"]:
        print(f"{p.name}: {p.stat().st_size / 1024:.0f} KiB")


if __name__ == "__main__":
    main()
