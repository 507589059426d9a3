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
train:             # the classifier (aero2 train / predict; docs/classifier.md)
  runs: 400         # designed training runs (aero2sim.design train set); dvc exp run -S train.runs=800
  heldout: 100      # shifted held-out runs (plus the paper's five conditions)
  duration: 30      # seconds per run
  seed: 0           # seed of both designs (the held-out one draws from its own stream)
