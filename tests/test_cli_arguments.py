"""What a newcomer meets on the command line: one line and exit 2 for every wrong or inconsistent
argument (no usage block), negative numbers read as values, nothing written on refusal."""

from __future__ import annotations

import json
import warnings

import pytest

from pipeline.cli import SUBCOMMANDS, main
from pipeline.logs import read_run


def _one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1, cap.err
    assert "usage:" not in cap.err and "Traceback" not in cap.err
    assert cap.out == ""
    return err[0]


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_every_command_reports_an_unknown_option_in_one_line(capsys, command):
    line = _one_line_error(capsys, [command, "x", "--no-such-option"])
    assert line.startswith(f"aero2 {command}: error:") and f"see 'aero2 {command} --help'" in line


def test_no_command_and_a_misspelt_command_are_one_line(capsys):
    line = _one_line_error(capsys, [])
    assert "give a command: simulate, info" in line
    line = _one_line_error(capsys, ["simulat"])
    assert "invalid choice: 'simulat'" in line


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["--gamma", "abc"], "argument --gamma: give one value per motor"),
        (["--gamma", "abc,0"], "argument --gamma: expected two numbers, got 'abc,0'"),
        (["--blades", "1.5,0"], "argument --blades: expected two whole numbers"),
        (["--blades", "9,0"], "argument --blades: each value must lie in 0..8"),
        (["--gamma", "0.5"], "give one value per motor, motor0,motor1 (e.g. 0.5,0"),
        (["--gamma", "0.5,0,0"], "give one value per motor"),
        (["--duration", "abc"], "argument --duration: expected a number, got 'abc'"),
        (["--duration", "0"], "argument --duration: must be > 0"),
        (["--runs", "0", "--scenario", "random"], "argument --runs: must be >= 1"),
        (["--variation", "2"], "argument --variation: must be <= 0.9"),
        (["--break-fraction", "1.5", "--blades", "1,0"], "argument --break-fraction: must be <= 1"),
        (["--seed", "1.5"], "argument --seed: invalid int value"),
    ],
)
def test_simulate_wrongly_typed_values_are_one_line(tmp_path, monkeypatch, capsys, argv, msg):
    monkeypatch.chdir(tmp_path)
    line = _one_line_error(capsys, ["simulate", "--out", "run.mcap", *argv])
    assert msg in line
    assert list(tmp_path.iterdir()) == []


def test_a_negative_value_is_a_value_not_an_option(tmp_path, monkeypatch, capsys):
    """argparse before 3.13 read '-0.1,0' as an unknown option: "expected one argument"."""
    monkeypatch.chdir(tmp_path)
    line = _one_line_error(capsys, ["simulate", "--out", "run.mcap", "--gamma", "-0.1,0"])
    assert "argument --gamma: each value must lie in 0..1; got '-0.1,0'" in line
    line = _one_line_error(capsys, ["simulate", "--out", "run.mcap", "--onset", "-2", "--gamma", "0.5,0"])
    assert "argument --onset: must be >= 0; got '-2'" in line
    line = _one_line_error(capsys, ["calibrate", "x.csv", "--out", "r.yaml", "--signs", "-1,2"])
    assert "--signs must be 'auto' or PITCH,YAW" in line  # -1,2 reached the command as a value


@pytest.mark.parametrize(
    "argv,msg",
    [
        # a fault that never starts, yet the run would be labelled faulty
        (["--duration", "10", "--onset", "50", "--gamma", "0.5,0"], "--onset 50 s is not before the end of the run"),
        (["--duration", "10", "--sensor-fault", "pitch:bias:0.1:20"], "starts at 20 s, not before the end"),
        # options that would be silently ignored
        (["--onset", "3"], "--onset shapes the loss of effectiveness of --gamma, and no --gamma > 0 is given"),
        (["--blades", "1,0", "--onset", "3"], "broken blades, --blades, are present from t = 0"),
        (["--profile", "incipient", "--gamma", "0,0"], "--profile shapes the loss of effectiveness"),
        (["--pattern", "adjacent"], "--pattern describes broken blades, and no --blades > 0 is given"),
        (["--runs", "3"], "--runs applies to --scenario random"),
        (["--format", "csv"], "--format applies to --scenario sets; one run's follows --out's suffix"),
        (["--baseline", "0,5"], "--baseline is the online estimator's window: add --estimate or --accommodate"),
        (["--model", "paper", "--params", "rig.yaml"], "--params describe the hardware plant; --model paper"),
        (["--reference", "freedecay", "--controller", "pd"], "--reference freedecay runs open loop"),
    ],
)
def test_simulate_inconsistent_arguments_for_one_run(tmp_path, monkeypatch, capsys, argv, msg):
    monkeypatch.chdir(tmp_path)
    assert msg in _one_line_error(capsys, ["simulate", "--out", "run.mcap", *argv])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "scenario,argv,msg",
    [
        ("paper", ["--gamma", "0.5,0"], "--gamma does not apply to --scenario paper: its five propeller conditions"),
        ("paper", ["--runs", "3"], "--runs applies to --scenario random"),
        ("fig7", ["--blades", "1,0"], "--blades does not apply to --scenario fig7: Fig. 7 fixes"),
        ("fig7", ["--pattern", "adjacent"], "--pattern does not apply to --scenario fig7"),
        ("random", ["--noise", "2"], "--noise does not apply to --scenario random: it draws each run's"),
        ("random", ["--reference", "sine"], "--reference does not apply to --scenario random"),
    ],
)
def test_simulate_options_a_scenario_set_fixes_are_refused(tmp_path, monkeypatch, capsys, scenario, argv, msg):
    monkeypatch.chdir(tmp_path)
    assert msg in _one_line_error(capsys, ["simulate", "--scenario", scenario, "--out", "d", *argv])
    assert list(tmp_path.iterdir()) == []


def test_simulate_consistent_arguments_still_run(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    argv = ["simulate", "--out", str(out), "--duration", "2", "--gamma", "0.5,0", "--onset", "1", "--json"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["runs"][0]["location"] == "motor0"
    r = read_run(out)
    assert r.labels.gamma == (0.5, 0.0) and r.labels.onset == 1.0
    d = tmp_path / "paper"
    argv = ["simulate", "--scenario", "paper", "--out", str(d), "--duration", "1", "--pattern", "adjacent"]
    assert main(argv) == 0


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["--validate", "x.csv", "--params", "r.yaml", "--holdout", "0.3"], "--holdout is an option of a calibration"),
        (["--validate", "x.csv", "--params", "r.yaml", "--no-offset"], "--no-offset is an option of a calibration"),
        (["x.csv", "--out", "r.yaml", "--free", "Kpp,Ksp", "--fix", "Ksp"], "--free and --fix both name Ksp"),
        (["x.csv", "--out", "r.yaml", "--holdout", "abc"], "argument --holdout: invalid float value"),
    ],
)
def test_calibrate_inconsistent_arguments(tmp_path, monkeypatch, capsys, argv, msg):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.csv").write_text("time,pitch\n0,0\n")
    assert msg in _one_line_error(capsys, ["calibrate", *argv])


def test_features_model_without_the_estimator_is_refused(tmp_path, capsys):
    line = _one_line_error(
        capsys,
        ["features", str(tmp_path), "--out", str(tmp_path / "f.parquet")]
        + [
            "--no-estimator",
            "--model",
            "paper",
        ],
    )
    assert "--no-estimator leaves the estimator out" in line


def test_a_library_message_with_newlines_is_still_one_line(tmp_path, capsys):
    """pandas' CSV parser ends its message with a newline; the user still gets one line (found by fuzzing)."""
    table = tmp_path / "f.csv"
    table.write_text("run,a,b\nx,1,2\ny,1,2,3\n")
    line = _one_line_error(capsys, ["report", str(table), "--out", str(tmp_path / "r.html")])
    assert "not a readable feature table" in line and line.endswith(")")
    assert not (tmp_path / "r.html").exists()


def test_a_closed_stdout_stops_quietly(tmp_path, monkeypatch, capsys):
    """``aero2 info LOG | head``: the reader went away; no traceback, the exit status of a SIGPIPE."""
    import io
    import os

    import pipeline.cli as cli

    assert main(["simulate", "--out", str(tmp_path / "r.mcap"), "--duration", "1"]) == 0
    capsys.readouterr()

    class Closed(io.StringIO):
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

        def fileno(self):
            return fd

    fd = os.open(tmp_path / "sink", os.O_WRONLY | os.O_CREAT)  # main points it at /dev/null
    monkeypatch.setattr(cli.sys, "stdout", Closed())
    try:
        assert main(["info", str(tmp_path / "r.mcap")]) == 141
    finally:
        monkeypatch.undo()
        os.close(fd)
    assert "Traceback" not in capsys.readouterr().err


@pytest.fixture(scope="module")
def blade_run(tmp_path_factory):
    """The README's first example, 10 s long: one broken blade on motor0."""
    p = tmp_path_factory.mktemp("blade") / "run.mcap"
    assert main(["-q", "simulate", "--out", str(p), "--duration", "10", "--blades", "1,0"]) == 0
    return p


@pytest.mark.slow
def test_diagnose_a_baseline_past_the_log_is_one_line(blade_run, capsys):
    """Issue 14, item 1: '--baseline 20,30' on a 10 s log printed "summary after 30 s" and exit 0."""
    capsys.readouterr()
    line = _one_line_error(capsys, ["diagnose", str(blade_run), "--baseline", "20,30"])
    assert "ends after the log" in line


@pytest.mark.slow
def test_diagnose_baseline_to_the_end_warns_nothing_and_says_what_blade_breaks_need(blade_run, capsys):
    """Issue 14, items 2 and 4: '--baseline 0,9.9' printed "Mean of empty slice"; a blade break read as
    "fault not detected" with no word on what the estimator can see."""
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["diagnose", str(blade_run), "--baseline", "0,9.9"]) == 0
        assert main(["diagnose", str(blade_run)]) == 0
    assert not [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    out = capsys.readouterr().out
    assert "loss of effectiveness from about 0.3" in out and "blade" in out
