# An 11 x N layout other labs log from the Aero 2 (e.g. the dondi01/quanser_aero2_project
# experiments in ../shared/real): one signal per row at 500 Hz, SI units and radians.
name: quanser-open-loop-11
description: >
  Aero 2 open-loop log, 11 rows: time, m0_voltage, m1_voltage, m0_current,
  m1_current, pitch, yaw, x_acc, z_acc, m0_speed, m1_speed (s, V, A, rad, m/s^2,
  rad/s) at 500 Hz. No references and no rates (rates are derived).
format: mat
variable: null
rows: [time, voltage0, voltage1, current0, current1, pitch, yaw, accel_x, accel_z, speed0, speed1]
row_names: [time, m0_voltage, m1_voltage, m0_current, m1_current, pitch, yaw, x_acc, z_acc, m0_speed, m1_speed]
detect:
  rows: 11
warnings:
  - >-
    voltage1 (row m1_voltage) is unreliable in the quanser-open-loop-11 layout: in
    the published logs it is a constant (16 V) that does not match motor 1's zero
    current and speed; do not trust motor-1 (yaw rotor) results from this row
notes: >
  Observed in the published data, not documented by its authors: only motor 0 is
  driven; m1_voltage is constant and contradicts motor 1's zero current and speed;
  in NO_WEIGHTS_4V m0_voltage reads 8 V although the file name says 4 V (the row
  is kept as logged).
