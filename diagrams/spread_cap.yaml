# The default scenario with a cap on how far the estimator's motion noise widens the particle
# cloud (estimator.motion_spread_cap_mm, beyond the paper): after each update's displacement
# and noise the particles are drawn toward their weighted mean until their spread along x and
# along y is at most 2 mm, or the spread before the update where the readings left it wider.
# Aimed at the estimate that runs away from a still object where no beam sees it (issue 14;
# docs/results/spread_cap/plan.md): with the paper's 0.8 mm per update and a finger on one
# side only, the penetration check turns the cloud's growing random walk into a drift away
# from the finger; a cloud of bounded width drifts only until its tail clears the finger.
# Compare: drake-hand experiment --scenario diagrams/spread_cap.yaml
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  motion_spread_cap_mm: 2.0
