# Parameters of the reproducible pipeline (dvc.yaml). Changing one re-runs the stages that use it.
simulate:
  duration: 60      # seconds per run
  seed: 0           # seed of the paper scenario set
  model: hardware   # plant model: hardware | paper | table1
cluster:
  dask: none        # none: local processes; local: a Dask LocalCluster; or a scheduler address (tcp://host:8786). Same outputs either way (docs/report.md)
report:
  real: ""          # a folder of real logs (MCAP, Quanser MAT, CSV) shown beside the simulated runs; "" = none
  dpi: 80           # resolution of the report's figures
