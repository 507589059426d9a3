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
  params: ""        # a rig file (aero2 calibrate) shown in the report: fitted parameters, fits, measured vs model; "" = none
detection:         # the detection table of aero2 diagnose (aero2 detection-table; docs/estimator.md section 14)
  healthy: 24       # healthy simulated rigs (0.4 h of data at 60 s)
  faulty: 24        # faulty runs: 8 faulty motors per gamma in 0.1, 0.3, 0.5, 0.7
  seed: 7           # seed of the healthy runs; the faulty ones use seed + 1
  duration: 60      # seconds per run (faults start at 25-40 s)
train:             # the classifier (aero2 train / predict; docs/classifier.md)
  runs: 400         # designed training runs (aero2sim.design train set); dvc exp run -S train.runs=800
  heldout: 100      # shifted held-out runs (plus the paper's five conditions)
  healthy: 200      # extra healthy runs of the held-out conditions: the false-alarm check (reports/metrics.json healthy)
  duration: 30      # seconds per run
  seed: 0           # seed of both designs (the held-out one draws from its own stream)
