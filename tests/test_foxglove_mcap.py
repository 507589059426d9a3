"""Today's logs read cleanly with Foxglove's own MCAP library (TypeScript, under node), indexed and streamed.

``tests/foxglove/read_mcap.js`` opens a log with ``@mcap/core`` (zstd by ``@foxglove/wasm-zstd``) through
its summary index and as a 64 KiB-piece stream, CRCs checked, and prints per topic the message count,
first and last log_time and the sum of every JSON field; those must match what :func:`read_mcap` reads.
``.ci/run`` installs the npm packages (``npm ci`` in ``tests/foxglove``); without node or them the test
skips and says why.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
from pipeline.logs import read_mcap, write_mcap
from pipeline.logs.mcap_schema import METADATA_NAME, TOPICS, WRITER_LIBRARY
from pipeline.run import runs_from_simulation

HERE = Path(__file__).parent / "foxglove"
NODE = shutil.which("node")
MODULES = HERE / "node_modules" / "@mcap" / "core"

pytestmark = [
    pytest.mark.skipif(NODE is None, reason="node is not installed (the Foxglove MCAP library runs under node)"),
    pytest.mark.skipif(
        not MODULES.exists(), reason="npm packages missing: run 'npm ci' in tests/foxglove (.ci/run does)"
    ),
]


def _foxglove(path: Path) -> dict:
    out = subprocess.run([NODE, str(HERE / "read_mcap.js"), str(path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def _log(tmp_path: Path, **kw) -> Path:
    res = simulate([Scenario(duration=4.0, seed=5, blades=(1, 0), **kw)])
    run = runs_from_simulation(res)[0]
    run.data.loc[run.data.index[7], "accel_x"] = np.inf  # written as 1e999: JSON every parser reads as inf
    path = tmp_path / "run.mcap"
    write_mcap(run, path, chunk_size=64 * 1024)  # several chunks
    return path


def test_foxglove_reads_native_log_indexed_and_streamed(tmp_path):
    path = _log(tmp_path)
    fox = _foxglove(path)
    run = read_mcap(path)
    n = len(run.data)
    for how in ("indexed", "streamed"):
        got = fox[how]
        assert got["library"] == WRITER_LIBRARY
        assert got["metadata"][METADATA_NAME] == run.metadata_record()
        written = [s for s in TOPICS if any(c in run.data.columns for c in s.names)]
        assert set(got["topics"]) == {s.topic for s in written}
        assert got["messages"] == n * len(written)
        ns = np.rint(run.t * 1e9).astype(np.int64)
        for spec in written:
            top = got["topics"][spec.topic]
            assert top["count"] == n
            assert (int(top["first"]), int(top["last"])) == (ns[0], ns[-1])
            assert top["sums"]["t"] == pytest.approx(run.t.sum(), rel=1e-12)
            for key, col in spec.fields:
                if col in run.data.columns:
                    want = run.data[col].to_numpy().sum()
                    assert top["sums"][key] == pytest.approx(want, rel=1e-9, abs=1e-9) or (
                        np.isinf(want) and top["sums"][key] is None  # JSON.stringify(Infinity) is null
                    ), (spec.topic, key)
