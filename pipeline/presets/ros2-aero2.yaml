# A ROS 2 / Foxglove layout for the Aero 2 (our convention, not a Quanser standard):
# sensor_msgs/JointState on /joint_states with joints named pitch and yaw,
# sensor_msgs/Imu on /imu, and std_msgs/Float64MultiArray on /motor_voltage
# (data[0] = motor 0 / front rotor, data[1] = motor 1 / tail rotor). Works for CDR
# (ros2msg schema) and JSON encodings; time is the MCAP log_time.
name: ros2-aero2
description: >
  ROS 2 Aero 2 topics: /joint_states (position/velocity of joints pitch, yaw),
  /motor_voltage (Float64MultiArray, volts), /imu (sensor_msgs/Imu, optional).
format: mcap
signals:
  pitch: /joint_states.position@pitch
  yaw: /joint_states.position@yaw
  pitch_rate: /joint_states.velocity@pitch
  yaw_rate: /joint_states.velocity@yaw
  voltage0: /motor_voltage.data.0
  voltage1: /motor_voltage.data.1
  accel_x: /imu.linear_acceleration.x
  accel_y: /imu.linear_acceleration.y
  accel_z: /imu.linear_acceleration.z
  gyro_x: /imu.angular_velocity.x
  gyro_y: /imu.angular_velocity.y
  gyro_z: /imu.angular_velocity.z
time:
  source: log_time
detect:
  topics: [/joint_states, /motor_voltage]
notes: >
  Topics that are absent (e.g. no /imu) are skipped with a note; the state and
  command topics are required.
