"""Arguments several subcommands share."""

from __future__ import annotations

__all__ = ["add_map_argument", "add_dask_argument"]

MAP_HELP = (
    "mapping for logs not in the canonical layout: a preset name (quanser-pd-2dof, "
    "quanser-open-loop-11, ros2-aero2), a YAML file, 'VAR:t,voltage0,pitch_ref,pitch,...' "
    "(MAT rows / table columns by position) or '/topic.field=signal[unit],...' "
    "(MCAP fields, table columns); see docs/log-format.md"
)


def add_map_argument(parser) -> None:
    """``--map MAP`` (stored as ``mapping``), for every command that reads foreign logs."""
    parser.add_argument("--map", dest="mapping", metavar="MAP", help=MAP_HELP)


def add_dask_argument(parser) -> None:
    """``--dask ADDRESS|local|none`` (stored as ``dask``): run the work on a Dask cluster (docs/report.md)."""
    parser.add_argument(
        "--dask",
        metavar="ADDRESS",
        default="none",
        help="run on a Dask cluster: 'local' (a LocalCluster, one worker process per core) or a scheduler "
        "address (tcp://host:8786; the workers must see the same files); default 'none': local processes",
    )
