# The default scenario (nominal world) with the servos' current limit at 0.45 A instead of 0.3 A
# (docs/results/servo_current/plan.md): a measurement, not the default.
servo:
  current_limit: 0.45
