# The beam-width mismatch the paper diagnoses (section V-C): the simulated VL6180X sees a thin
# cone (half-angle 4 degrees, about 7 mm wide at 50 mm) while the particle filter's sensor model
# uses infinitesimal beams. Set estimator.cone_half_angle_deg to the same value to model it.
tof:
  cone_half_angle_deg: 4.0
  cone_rays: 19
