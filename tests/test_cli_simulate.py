"""``aero2 simulate`` through ``pipeline.cli.main``."""

import json

import pytest

from pipeline.cli import main
from pipeline.logs import read_run


def test_simulate_one_run_to_mcap(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    rc = main(
        [
            "simulate",
            "--out",
            str(out),
            "--duration",
            "3",
            "--seed",
            "7",
            "--gamma",
            "0.3,0",
            "--onset",
            "1",
            "--blades",
            "1,0",
            "--json",
        ]
    )
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["written"] == [str(out)]
    run = read_run(out)
    assert run.meta.seed == 7 and run.meta.model == "hardware"
    assert run.labels.blades == (1, 0) and run.labels.location == "motor0"
    assert run.labels.gamma[0] > 0.3 and run.labels.onset == 1.0
    assert run.has("accel_x", "speed0", "angle0")
    assert run.data.shape[0] == 1500


def test_simulate_paper_scenario_set(tmp_path, capsys):
    rc = main(["simulate", "--scenario", "paper", "--out", str(tmp_path / "paper"), "--duration", "2"])
    assert rc == 0
    files = sorted(p.name for p in (tmp_path / "paper").iterdir())
    assert files == ["1-blade.mcap", "2-blade.mcap", "4-blade.mcap", "8-blade.mcap", "healthy.mcap"]
    assert read_run(tmp_path / "paper" / "4-blade.mcap").labels.blades == (2, 2)


def test_simulate_random_set_as_parquet(tmp_path):
    d = tmp_path / "train"
    assert (
        main(
            [
                "simulate",
                "--scenario",
                "random",
                "--runs",
                "3",
                "--out",
                str(d),
                "--duration",
                "1",
                "--format",
                "parquet",
                "--seed",
                "4",
            ]
        )
        == 0
    )
    files = sorted(d.iterdir())
    assert [f.suffix for f in files] == [".parquet"] * 3
    runs = [read_run(f) for f in files]
    assert {r.meta.scenario for r in runs} == {"healthy", "loe", "blades"}


def test_simulate_paper_model_csv(tmp_path):
    out = tmp_path / "p.csv"
    assert main(["simulate", "--out", str(out), "--duration", "2", "--model", "paper", "--controller", "lqr"]) == 0
    run = read_run(out)
    assert run.meta.model == "paper" and not run.has("accel_x")


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["--out", "x.txt"], "--out must end in"),
        (["--out", "x.mcap", "--gamma", "2,0"], "argument --gamma: each value must lie in 0..1"),
        (["--out", "d.mcap", "--scenario", "paper"], "must be a directory"),
        (["--out", "x.mcap", "--params", "missing.yaml"], "missing.yaml"),
    ],
)
def test_simulate_bad_input_exit_2(tmp_path, monkeypatch, capsys, argv, msg):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", *argv, "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and msg in err[0]
    assert not any(tmp_path.glob("*.mcap"))


def test_simulate_bad_option_value_is_usage_error(capsys):
    assert main(["simulate", "--out", "x.mcap", "--blades", "a,b"]) == 2
    assert "expected two whole numbers" in capsys.readouterr().err
