# The reproducible pipeline: `dvc repro` runs it from a fresh clone (no network, no remote).
stages:
  simulate_paper:
    desc: The paper's five propeller conditions (healthy; 1 blade on motor0; 2, 4, 8 split per motor) as MCAP logs
    cmd: aero2 simulate --scenario paper --out data/paper --duration ${simulate.duration} --seed ${simulate.seed} --model ${simulate.model} --dask ${cluster.dask}
    deps:
      - aero2sim
      - pipeline/simulation.py
      - pipeline/cluster.py
      - pipeline/commands/simulate.py
    params:
      - simulate
      - cluster
    outs:
      - data/paper
  fig7:
    desc: The paper's Fig. 7 -- Gamma = [0.7, 0.7] at 10 s on the paper model, estimator with and without accommodation
    cmd: aero2 simulate --scenario fig7 --out data/fig7
    deps:
      - aero2sim
      - pipeline/simulation.py
      - pipeline/report/figures.py
      - pipeline/commands/simulate.py
    outs:
      - data/fig7
  features_paper:
    desc: Feature table (one row per log; time response, voltages, spectral peak, motors, rotor-harmonic vibration, estimator) of the paper's five conditions
    cmd: aero2 features data/paper --out data/features/paper.parquet --model ${simulate.model} --dask ${cluster.dask}
    deps:
      - data/paper
      - pipeline/features
      - pipeline/diagnosis.py
      - pipeline/cluster.py
      - pipeline/commands/features.py
    params:
      - simulate.model
      - cluster
    outs:
      - data/features/paper.parquet
  simulate_freedecay:
    desc: Table 6's experiment -- each of the five conditions released from 0.35 rad pitch, open loop (controller and motors off)
    cmd: aero2 simulate --scenario paper --reference freedecay --format parquet --out data/freedecay --duration ${simulate.duration} --seed ${simulate.seed} --model ${simulate.model}
    deps:
      - aero2sim
      - pipeline/simulation.py
      - pipeline/commands/simulate.py
    params:
      - simulate
    outs:
      - data/freedecay
  features_freedecay:
    desc: Feature table of the free decays (pitch_free_omega_n is Table 6's natural frequency)
    cmd: aero2 features data/freedecay --out data/features/freedecay.parquet --no-estimator
    deps:
      - data/freedecay
      - pipeline/features
      - pipeline/commands/features.py
    outs:
      - data/features/freedecay.parquet
  detection:
    desc: Detection table of aero2 diagnose -- healthy and faulty simulated rigs (stiction, slow rotors, +-15 % variation, PD / LQI, square / steps / sine), false alarms per hour (and of the real logs of report.real) against detection rate, delay and gamma error per fault size
    cmd: aero2 detection-table --healthy ${detection.healthy} --faulty ${detection.faulty} --seed ${detection.seed} --duration ${detection.duration} --real "${report.real}" --out reports/detection.json
    deps:
      - aero2sim
      - pipeline/detection_table.py
      - pipeline/diagnosis.py
      - pipeline/calibration
      - pipeline/commands/detection_table.py
      - pipeline/run.py
      - pipeline/logs
    params:
      - detection
      - report.real
    metrics:
      - reports/detection.json
  report:
    desc: HTML report beside the paper -- Tables 2-6 with ours and the differences, the findings checked, Figs 6 and 7, vibration orders, real logs (report.real), one offline page
    cmd: aero2 report data/features/paper.parquet --open-loop data/features/freedecay.parquet --logs data/paper --fig7 data/fig7 --real "${report.real}" --dpi ${report.dpi} --classifier reports/metrics.json --detection reports/detection.json --params "${report.params}" --out reports/index.html --metrics reports/paper_tables.json
    deps:
      - reports/metrics.json
      - reports/detection.json
      - data/features/paper.parquet
      - data/features/freedecay.parquet
      - data/paper
      - data/fig7
      - pipeline/report
      - pipeline/commands/report.py
    params:
      - report
    outs:
      - reports/index.html
    metrics:
      - reports/paper_tables.json:
          cache: false
  train_set:
    desc: Designed training runs (healthy; broken blades in every pattern; loss of effectiveness; sensor faults; both motors; every reference and controller, rig variation) simulated into the classifier's windowed feature table
    cmd: aero2 train --scenario train --runs ${train.runs} --seed ${train.seed} --duration ${train.duration} --table data/classify/train.parquet --json
    deps:
      - aero2sim
      - pipeline/simulation.py
      - pipeline/features
      - pipeline/diagnosis.py
      - pipeline/classify/dataset.py
      - pipeline/classify/schema.py
    params:
      - train
    outs:
      - data/classify/train.parquet
  heldout_set:
    desc: The shifted held-out runs (unseen seeds, wider parameter mismatch, more noise) and the paper's five conditions, as a feature table
    cmd: aero2 train --scenario heldout --runs ${train.heldout} --seed ${train.seed} --duration ${train.duration} --table data/classify/heldout.parquet --json
    deps:
      - aero2sim
      - pipeline/simulation.py
      - pipeline/features
      - pipeline/diagnosis.py
      - pipeline/classify/dataset.py
      - pipeline/classify/schema.py
    params:
      - train
    outs:
      - data/classify/heldout.parquet
  healthy_set:
    desc: The false-alarm check -- healthy runs of the held-out conditions (own seeds), as a feature table
    cmd: aero2 train --scenario healthy --runs ${train.healthy} --seed ${train.seed} --duration ${train.duration} --table data/classify/healthy.parquet --json
    deps:
      - aero2sim
      - pipeline/simulation.py
      - pipeline/features
      - pipeline/diagnosis.py
      - pipeline/classify/dataset.py
      - pipeline/classify/schema.py
    params:
      - train
    outs:
      - data/classify/healthy.parquet
  train:
    desc: The diagnosis model (per signal set - location, kind, blades and gamma per motor, novelty) trained on the training table; pipeline/classify/models/default.skops is a copy of it (not a dependency, so copying it does not re-run the stage)
    cmd: aero2 train data/classify/train.parquet --out models/diagnosis.skops --json
    deps:
      - data/classify/train.parquet
      - pipeline/classify/schema.py
      - pipeline/classify/heads.py
      - pipeline/classify/novelty.py
      - pipeline/classify/model.py
      - pipeline/classify/training.py
      - pipeline/classify/fingerprint.py
      - pipeline/classify/modelfile.py
      - pipeline/commands/train.py
    outs:
      - models/diagnosis.skops
  evaluate:
    desc: Held-out scores of the model (confusion matrices, blade counts, gamma, the paper's conditions, permutation ranking) -> reports/metrics.json
    cmd: aero2 predict data/classify/heldout.parquet --healthy data/classify/healthy.parquet --model models/diagnosis.skops --metrics reports/metrics.json --figures reports/classifier
    deps:
      - data/classify/heldout.parquet
      - data/classify/healthy.parquet
      - models/diagnosis.skops
      - pipeline/classify/model.py
      - pipeline/classify/evaluate.py
      - pipeline/classify/modelfile.py
      - pipeline/commands/predict.py
    outs:
      - reports/classifier
    metrics:
      - reports/metrics.json:
          cache: false
