# Quanser Aero 2, 2-DOF PD example (Simulink/QUARC): the model logs a 7 x N matrix
# (one signal per row) at 500 Hz, in radians and volts. Any variable name; the
# matrix may also be stored N x 7 (it is transposed), or as a "To Workspace"
# struct with time and 6 value columns.
name: quanser-pd-2dof
description: >
  Quanser Aero 2 2-DOF PD example log: 7 rows t, Vp, pitch_ref, pitch, Vy,
  yaw_ref, yaw (s, V, rad) at 500 Hz. Rates are not logged; they are derived.
format: mat
variable: null
rows: [time, voltage0, pitch_ref, pitch, voltage1, yaw_ref, yaw]
row_names: [t, Vp, pitch_ref, pitch, Vy, yaw_ref, yaw]
detect:
  rows: 7
notes: >
  Source: FACTS.md (Quanser 2-DOF PD example). motor0 = front/main rotor (Vp,
  pitch), motor1 = back/tail rotor (Vy, yaw).
