# The fingertip ToF modules spread over a wider arc: 45 degrees between neighbours instead of
# the paper's 25, about the same 60-degree tilt (modules at -7.5, 37.5, 82.5, 127.5 degrees from
# the palmar normal toward the distal direction). The arc's centre line, and so the preset
# grasp, is today's; only what the beams see changes. At the grasps MPPI makes along the default
# task, 31 % of the beams end on the object instead of 21 % (`drake-hand bench beams`,
# docs/hand_design.md "Where the beams look"); compare with
#   drake-hand experiment --sensing proximity --scenario diagrams/tof_wide_arc.yaml
fingertip:
  tof_arc_tilt_deg: 60.0
  tof_spacing_deg: 45.0
