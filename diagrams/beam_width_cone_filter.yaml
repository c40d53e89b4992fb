# The beam-cone comparison's other arm: the simulated sensor has the 4 degree cone of
# beam_width.yaml, and the particle filter's sensor model casts a cone too (7 rays, nearest
# hit) instead of the paper's infinitesimal beam. Compare (>= 10 evaluation seeds each):
#   drake-hand experiment --scenario diagrams/beam_width.yaml --sensing proximity --seeds evaluation
#   drake-hand experiment --scenario diagrams/beam_width_cone_filter.yaml --sensing proximity --seeds evaluation
tof:
  cone_half_angle_deg: 4.0
  cone_rays: 19
estimator:
  cone_half_angle_deg: 4.0
  cone_rays: 7
