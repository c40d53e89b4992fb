# drake-hand hardware driver configuration (schema: drake_hand.hardware.config.HardwareConfig).
# Orderings: motors/servos left, right; joints/encoders/brakes left_j0..2, right_j0..2.
# Units: rad, s, Hz. The servos' current limit and motor position limits are the scenario's
# `servo` section (drake_hand.hardware.config.ServoConfig), shared with the simulation.

# Dynamixel Protocol 2.0 bus (XM430-W350-R, current-based position mode 5).
dynamixel_port: /dev/ttyUSB0
baud_rate: 57600
servo_ids: [1, 2]
position_p_gain: 800        # Position P Gain register (P = 800 / 128)
motor_directions: [1, 1]    # +1 if a positive servo count winds the tendon
motor_zero_offsets: [0.0, 0.0]   # servo angle (rad) at which the tendon is just taut
servo_timeout_ms: 34.0        # reply timeout (SDK default); lower with a low-latency USB adapter
servo_stale_timeout: 0.1      # s without an accepted reply => servo not fresh (values kept)

# Encoder / ToF / brake board (docs/board_protocol.md).
board_port: /dev/ttyACM0
board_baud: 115200
encoder_zero_offsets: [0, 0, 0, 0, 0, 0]   # raw counts at joint angle 0 (straight)
encoder_directions: [1, 1, 1, 1, 1, 1]     # +1 if counts increase with flexion
joint_lower_limits: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
joint_upper_limits: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966,
                     1.5707963267948966, 1.5707963267948966, 1.5707963267948966]
board_stale_timeout: 0.2
board_reconnect_min: 0.1     # s, first back-off after a port (board or Dynamixel) vanished
board_reconnect_max: 2.0     # s, back-off cap

# Safety: no command for command_timeout s => motors hold present position, brakes = safe_brakes.
command_timeout: 0.5
safe_brakes: [1, 1, 1, 1, 1, 1]

# LCM ("" = the LCM default URL).
lcm_url: ""
status_channel: HAND_STATUS
command_channel: HAND_COMMAND
status_rate: 30.0
# Hardware interface (Drake side): status older than this (s), or a stale board or servo in it
# => hold motors, brakes on.
status_max_age: 0.2
