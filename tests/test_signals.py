"""The signal schema (pipeline.signals): one record per canonical signal, used by every reader and writer."""

from __future__ import annotations

import hashlib
import io

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader

from aero2sim import simulation as sim
from pipeline.errors import InputError
from pipeline.logs import write_mcap
from pipeline.logs.units import UNITS
from pipeline.run import Run, RunMeta
from pipeline.signals import (
    CANONICAL_SIGNALS,
    COMMAND_SIGNALS,
    DERIVED_SIGNALS,
    GROUPS,
    LIMITS,
    LOG_REQUIRED_SIGNALS,
    REQUIRED_SIGNALS,
    SIGNALS,
    STATE_SIGNALS,
    canonical_order,
    group,
    limited_by,
    signal,
)

#: sha256 of each native topic's JSON Schema with every field present, as written before the schema
#: moved to pipeline.signals: logs written then must read the same, and Foxglove layouts keep working.
SCHEMA_SHA256 = {
    "/aero2/state": "58b69547c52cd6f5578836f295123e5ae00eb20411e587afbd79590ab96f19a8",
    "/aero2/reference": "d6bfb817918e621baa8b7e172b139205d44fb9f3987443e71828e41787c63ea8",
    "/aero2/command": "559217b804744bff360f3486d09c19230717cb286b86498d2874f08e6c526218",
    "/aero2/motor": "4bafdb8df3a0bbba98aeefe7e38833a18ff358cdbbc0a2f23fefbc43e275cb2e",
    "/aero2/imu": "1134077f952808328ac1347fc4094b60c4e32047b09c46e2227d9d37b51bd547",
    "/aero2/diagnosis": "fbb61225b85a8fd1879d0523aba000668730205a752f4eff71295eb68f3ecf58",
}


def test_native_mcap_schemas_are_unchanged():
    n = 5
    data = pd.DataFrame(
        np.zeros((n, len(CANONICAL_SIGNALS))),
        index=pd.Index(np.arange(n) / 500.0, name="time"),
        columns=list(CANONICAL_SIGNALS),
    )
    buf = io.BytesIO()
    write_mcap(Run(data, RunMeta(sample_rate=500.0)), buf)
    summary = make_reader(io.BytesIO(buf.getvalue())).get_summary()
    got = {ch.topic: hashlib.sha256(summary.schemas[ch.schema_id].data).hexdigest() for ch in summary.channels.values()}
    assert got == SCHEMA_SHA256


def test_groups_partition_the_canonical_signals_in_order():
    assert tuple(s.name for g in GROUPS for s in g.signals) == CANONICAL_SIGNALS
    assert all(s.group == g.name for g in GROUPS for s in g.signals)
    assert [g.topic for g in GROUPS] == [f"/aero2/{g.name}" for g in GROUPS]
    assert dict(group("reference").fields) == {"pitch": "pitch_ref", "yaw": "yaw_ref"}


def test_required_signals_one_answer():
    """A Run carries state and command; a foreign log must supply them but for the derivable rates."""
    assert REQUIRED_SIGNALS == STATE_SIGNALS + COMMAND_SIGNALS
    assert [g.name for g in GROUPS if g.required] == ["state", "command"]
    assert DERIVED_SIGNALS == ("pitch_rate", "yaw_rate")
    assert LOG_REQUIRED_SIGNALS == ("pitch", "yaw", "voltage0", "voltage1")
    for name in DERIVED_SIGNALS:
        src = signal(signal(name).derived_from)
        assert src.required and src.dimension == "angle" and signal(name).dimension == "rate"


def test_units_dimensions_and_limits_agree():
    for s in SIGNALS:
        assert UNITS[s.unit] == (s.dimension, 1.0), s.name  # the SI unit converts with factor 1
    for lim in LIMITS:
        assert limited_by(lim), lim.name
        assert {signal(n).unit for n in limited_by(lim)} == {lim.unit}, lim.name
        assert all(top > lim.max_abs for _, top in lim.hints), lim.name


def test_simulator_logs_canonical_signals():
    """aero2sim cannot import pipeline: it keeps its own names, which must be canonical."""
    logged = set(sim.LOGGED_HARDWARE) | set(sim.LOGGED_PAPER) | {"gamma0", "gamma1", "detected"}
    assert logged <= set(CANONICAL_SIGNALS), logged - set(CANONICAL_SIGNALS)
    assert set(REQUIRED_SIGNALS) <= set(sim.LOGGED_PAPER)


def test_lookups_and_order():
    assert signal("voltage0").unit == "V"
    with pytest.raises(InputError, match="not a canonical signal"):
        signal("theta")
    with pytest.raises(InputError, match="unknown signal group"):
        group("gps")
    assert canonical_order(["x", "voltage0", "pitch"]) == ["pitch", "voltage0", "x"]
