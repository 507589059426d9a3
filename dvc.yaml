# The reproducible pipeline: `dvc repro` runs it from a fresh clone (no network, no remote).
stages:
  simulate_paper:
    desc: The paper's five propeller conditions (healthy; 1 blade on motor0; 2, 4, 8 split per motor) as MCAP logs
    cmd: aero2 simulate --scenario paper --out data/paper --duration ${simulate.duration} --seed ${simulate.seed} --model ${simulate.model}
    deps:
      - aero2sim
      - pipeline/commands/simulate.py
    params:
      - simulate
    outs:
      - data/paper
