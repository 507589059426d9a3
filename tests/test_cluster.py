"""--dask: simulate and features on a Dask cluster give the same bytes as local processes (pipeline.cluster)."""

from __future__ import annotations

import pytest

from pipeline.cli import main
from pipeline.cluster import LOCAL, check_address
from pipeline.errors import InputError


def test_addresses():
    assert check_address(None) is None and check_address("") is None and check_address("none") is None
    assert check_address(" Local ") == LOCAL
    assert check_address("tcp://10.0.0.5:8786") == "tcp://10.0.0.5:8786" and check_address("sched:8786") == "sched:8786"
    with pytest.raises(InputError, match="scheduler address"):
        check_address("my-cluster")


def test_bad_address_is_one_line(tmp_path, capsys):
    assert main(["simulate", "--scenario", "paper", "--out", str(tmp_path / "p"), "--dask", "nowhere"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--dask" in err and len(err.splitlines()) == 1
    assert main(["simulate", "--scenario", "paper", "--out", str(tmp_path / "p"), "--chunk", "0"]) == 2


@pytest.mark.slow
def test_local_cluster_gives_identical_logs_and_tables(tmp_path):
    a, b = tmp_path / "local", tmp_path / "dask"
    base = ["simulate", "--scenario", "paper", "--duration", "2", "--seed", "3"]
    assert main([*base, "--out", str(a)]) == 0  # local processes (2 workers, one batch each)
    assert main([*base, "--out", str(b), "--dask", "local", "--chunk", "2"]) == 0  # 3 tasks on a LocalCluster
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir()) and len(names) == 5
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    fa, fb = tmp_path / "fa.parquet", tmp_path / "fb.parquet"
    assert main(["features", str(a), "--out", str(fa)]) == 0
    assert main(["features", str(a), "--out", str(fb), "--dask", "local"]) == 0
    assert fa.read_bytes() == fb.read_bytes()
