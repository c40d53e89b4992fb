"""The Dynamixel XM430-W350-R: its control table (Protocol 2.0) and units, in one place.

The driver's `ServoBus`, the servo emulator and the configuration read addresses, sizes, ranges
and units from here (ROBOTIS e-Manual, XM430-W350; firmware 48).
"""

import math

MODEL_NUMBER = 1020
FIRMWARE_VERSION = 48
COUNTS_PER_REV = 4096  # Present / Goal Position counts per shaft revolution
RAD_PER_COUNT = 2.0 * math.pi / COUNTS_PER_REV
AMP_PER_CURRENT_UNIT = 2.69e-3  # Current Limit, Goal / Present Current unit, A
CURRENT_LIMIT_MAX = 1193  # Current Limit register maximum, units (3.21 A)
RPM_PER_VELOCITY_UNIT = 0.229
RAD_S_PER_VELOCITY_UNIT = RPM_PER_VELOCITY_UNIT * 2.0 * math.pi / 60.0
MULTI_TURN_LIMIT = 1_048_575  # |Goal Position| in extended / current-based position modes
OPERATING_MODES = (0, 1, 3, 4, 5, 16)
MODE_CURRENT_BASED_POSITION = 5
POSITION_P_GAIN_MAX = 16383
#: Hardware Error Status (address 70) bits.
HARDWARE_ERROR_BITS = {0: "input voltage", 2: "overheating", 3: "motor encoder",
                       4: "electrical shock", 5: "overload"}
#: The Alert bit of a status packet's error byte: a hardware error is latched.
ALERT_BIT = 0x80
#: Baud Rate register values by baud.
BAUD_RATES = {9600: 0, 57600: 1, 115200: 2, 1_000_000: 3, 2_000_000: 4, 3_000_000: 5,
              4_000_000: 6, 4_500_000: 7}

ADDR_MODEL_NUMBER, ADDR_ID, ADDR_BAUD_RATE, ADDR_OPERATING_MODE = 0, 7, 8, 11
ADDR_CURRENT_LIMIT, ADDR_VELOCITY_LIMIT = 38, 44
ADDR_MAX_POSITION_LIMIT, ADDR_MIN_POSITION_LIMIT = 48, 52
ADDR_TORQUE_ENABLE, ADDR_HARDWARE_ERROR_STATUS = 64, 70
ADDR_POSITION_P_GAIN, ADDR_GOAL_CURRENT, ADDR_PROFILE_VELOCITY = 84, 102, 112
ADDR_GOAL_POSITION, ADDR_MOVING, ADDR_PRESENT_CURRENT = 116, 122, 126
ADDR_PRESENT_VELOCITY, ADDR_PRESENT_POSITION = 128, 132
ADDR_PRESENT_INPUT_VOLTAGE, ADDR_PRESENT_TEMPERATURE = 144, 146
#: Present Current (2) + Present Velocity (4) + Present Position (4), read in one go.
PRESENT_STATE_LENGTH = 10
EEPROM_END = 64  # addresses below are EEPROM: writable only with torque off
TABLE_SIZE = 147

#: (name, address, size, default, writable, signed, min, max) of every control-table item.
CONTROL_TABLE = [
    ("model_number", 0, 2, MODEL_NUMBER, False, False, None, None),
    ("model_information", 2, 4, 0, False, False, None, None),
    ("firmware_version", 6, 1, FIRMWARE_VERSION, False, False, None, None),
    ("id", 7, 1, 1, True, False, 0, 252),
    ("baud_rate", 8, 1, 1, True, False, 0, 7),
    ("return_delay_time", 9, 1, 250, True, False, 0, 254),
    ("drive_mode", 10, 1, 0, True, False, 0, 13),
    ("operating_mode", 11, 1, 3, True, False, 0, 16),
    ("secondary_id", 12, 1, 255, True, False, 0, 255),
    ("protocol_type", 13, 1, 2, True, False, 1, 2),
    ("homing_offset", 20, 4, 0, True, True, -MULTI_TURN_LIMIT, MULTI_TURN_LIMIT),
    ("moving_threshold", 24, 4, 10, True, False, 0, 1023),
    ("temperature_limit", 31, 1, 80, True, False, 0, 100),
    ("max_voltage_limit", 32, 2, 160, True, False, 60, 160),
    ("min_voltage_limit", 34, 2, 95, True, False, 60, 160),
    ("pwm_limit", 36, 2, 885, True, False, 0, 885),
    ("current_limit", 38, 2, CURRENT_LIMIT_MAX, True, False, 0, CURRENT_LIMIT_MAX),
    ("velocity_limit", 44, 4, 200, True, False, 0, 1023),
    ("max_position_limit", 48, 4, 4095, True, False, 0, 4095),
    ("min_position_limit", 52, 4, 0, True, False, 0, 4095),
    ("startup_configuration", 60, 1, 0, True, False, 0, 3),
    ("shutdown", 63, 1, 52, True, False, 0, 255),
    ("torque_enable", 64, 1, 0, True, False, 0, 1),
    ("led", 65, 1, 0, True, False, 0, 1),
    ("status_return_level", 68, 1, 2, True, False, 0, 2),
    ("registered_instruction", 69, 1, 0, False, False, None, None),
    ("hardware_error_status", 70, 1, 0, False, False, None, None),
    ("velocity_i_gain", 76, 2, 1920, True, False, 0, 16383),
    ("velocity_p_gain", 78, 2, 100, True, False, 0, 16383),
    ("position_d_gain", 80, 2, 0, True, False, 0, 16383),
    ("position_i_gain", 82, 2, 0, True, False, 0, 16383),
    ("position_p_gain", 84, 2, 800, True, False, 0, 16383),
    ("feedforward_2nd_gain", 88, 2, 0, True, False, 0, 16383),
    ("feedforward_1st_gain", 90, 2, 0, True, False, 0, 16383),
    ("bus_watchdog", 98, 1, 0, True, False, 0, 127),
    ("goal_pwm", 100, 2, 885, True, True, -885, 885),
    ("goal_current", 102, 2, 1193, True, True, -1193, 1193),
    ("goal_velocity", 104, 4, 0, True, True, -1023, 1023),
    ("profile_acceleration", 108, 4, 0, True, False, 0, 32767),
    ("profile_velocity", 112, 4, 0, True, False, 0, 32767),
    ("goal_position", 116, 4, 0, True, True, -MULTI_TURN_LIMIT, MULTI_TURN_LIMIT),
    ("realtime_tick", 120, 2, 0, False, False, None, None),
    ("moving", 122, 1, 0, False, False, None, None),
    ("moving_status", 123, 1, 0, False, False, None, None),
    ("present_pwm", 124, 2, 0, False, True, None, None),
    ("present_current", 126, 2, 0, False, True, None, None),
    ("present_velocity", 128, 4, 0, False, True, None, None),
    ("present_position", 132, 4, 0, False, True, None, None),
    ("velocity_trajectory", 136, 4, 0, False, True, None, None),
    ("position_trajectory", 140, 4, 0, False, True, None, None),
    ("present_input_voltage", 144, 2, 120, False, False, None, None),
    ("present_temperature", 146, 1, 30, False, False, None, None),
]
ITEMS = {name: (addr, size, default, writable, signed, lo, hi)
         for name, addr, size, default, writable, signed, lo, hi in CONTROL_TABLE}
