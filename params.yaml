# Parameters of the reproducible pipeline (dvc.yaml). Changing one re-runs the stages that use it.
simulate:
  duration: 60      # seconds per run
  seed: 0           # seed of the paper scenario set
  model: hardware   # plant model: hardware | paper | table1
