"""The hand's SDF text, generated from its dimensions and the scenario's fingertip layout.

`models/hand.sdf` is `hand_sdf()` with the default `FingertipConfig` (written by
`python models/generate_hand_sdf.py`; tests/test_task_feasibility.py checks the committed file).
`add_hand_plant` loads that file by its package URL for the default layout and parses
`hand_sdf(scenario.fingertip)` for any other. The dimensions below are estimates, explained in
docs/hand_design.md; the module-arc radius and spacing are the paper's.
"""

from __future__ import annotations

import numpy as np

from drake_hand.scenario import FingertipConfig

# m: finger base at x = -/+b; proximal and middle links; distal joint to module-arc centre;
# the hand's plane (z). Module-arc and contact-surface radii (the paper's 15 mm, and 15 mm beyond).
b = 0.16; L0 = 0.09; L1 = 0.05; L_TIP = 0.035; zf = 0.07  # noqa: E702
R_ARC = 0.015
R_PAD = 0.030
# m: the palm plate's face toward the object (world y), the line of the proximal joints. The
# plate is a 20 mm thick box whose far face is this edge (hand_base at y = -0.03, plate centre
# 0.02 above it).
PALM_EDGE_Y = 0.0
PALM_PLATE_THICKNESS = 0.02
HAND_BASE_Y = -0.03
# rad: every finger joint turns from 0 (extended, where its spring holds it) to this flexion.
JOINT_UPPER_LIMIT = np.pi / 2


def module_angles_deg(fingertip: FingertipConfig) -> list[float]:
    """Each module's beam direction (deg from the palmar normal toward the distal direction,
    k = 0 most palmar): the arc's tilt +- half-spacings."""
    return [fingertip.tof_arc_tilt_deg + fingertip.tof_spacing_deg * (k - 1.5)
            for k in range(4)]


def hand_sdf(fingertip: FingertipConfig | None = None) -> str:
    """The hand's SDF text (`fingertip=None`: the default layout, i.e. models/hand.sdf)."""
    fingertip = fingertip or FingertipConfig()
    tilt, spacing = fingertip.tof_arc_tilt_deg, fingertip.tof_spacing_deg
    phis = module_angles_deg(fingertip)
    def fmt(*v): return " ".join(f"{x:.6g}" for x in v)
    out=[]
    A=out.append
    A(f'''<?xml version="1.0"?>
<!--
  The two-fingered, tendon-driven hand of Lancaster et al. (IROS 2022), for Drake.

  Seen from above (world frame W: x right, y along the straight fingers, z up out of the table).
  Each finger has three revolute joints (axis normal to the table, 0..90 degrees, positive =
  flexion toward the other finger), a return spring in every joint, and a fingertip with four
  VL6180X ToF modules on an arc of radius 15 mm at {spacing:g}-degree intervals; the PDMS contact surface
  is an arc of radius 30 mm (15 mm beyond the modules) about the same centre.

  ESTIMATES, not in the paper (chosen so that the paper's task is feasible: the cylinder of radius
  40 mm can be pinched by both fingertips, with contact normals within 45 degrees of the
  x axis, anywhere from (-45, 45) mm to (+45, 45) mm; checked by sampling joint configurations
  within the limits, see docs/hand_design.md):
    finger bases at x = -/+{b*1e3:.0f} mm, y = 0, in the plane z = {zf*1e3:.0f} mm (mid-height of the cylinder);
    proximal link {L0*1e3:.0f} mm, middle link {L1*1e3:.0f} mm, distal joint to fingertip-arc centre {L_TIP*1e3:.0f} mm;
    the module arc is centred on a direction tilted {tilt:g} degrees from the palmar normal toward the
    distal direction, so the modules point at {', '.join(f'{p:g}' for p in phis)} degrees from the palmar
    normal (k = 0 most palmar);
    link masses 40 g (proximal, middle) and 30 g (fingertip);
    joint damping 0.01 N m s/rad; joint springs 0.04 N m/rad with a rest angle of -0.3 rad, so a
    released finger rests against its 0 limit;
    tendon moment arms (drake_hand/station/tendon.py) 8 mm at every joint, spool radius 10 mm.
  The palm: a smooth plate between the finger bases whose edge is the line of the proximal
  joints (y = 0), 5 mm below the paper's cylinder at its initial pose (friction 0.1).
  Tendon spools: one body per finger on a revolute joint to the world, actuated (effort limit =
  XM430-W350-R stall torque 4.1 N m at 12 V); the implicit-PD gains and the current limit come
  from the scenario. The finger joints have effort 0 so that the SDF parser adds no actuator.

  Sensor frames `left_tof0..3`, `right_tof0..3`: origin at the module, beam along +z.
-->
<sdf version="1.9">
  <model name="hand">
    <link name="hand_base">
      <pose>0 {HAND_BASE_Y:.4g} 0.07 0 0 0</pose>
      <inertial><mass>1.0</mass><inertia><ixx>1e-3</ixx><iyy>1e-3</iyy><izz>1e-3</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
      <visual name="palm">
        <geometry><box><size>0.40 0.04 0.03</size></box></geometry>
        <material><diffuse>0.35 0.35 0.38 1</diffuse></material>
      </visual>
      <visual name="palm_plate">
        <pose>0 {PALM_EDGE_Y - HAND_BASE_Y - PALM_PLATE_THICKNESS / 2:.4g} 0 0 0 0</pose>
        <geometry><box><size>0.28 {PALM_PLATE_THICKNESS:.4g} 0.03</size></box></geometry>
        <material><diffuse>0.45 0.45 0.48 1</diffuse></material>
      </visual>
      <!-- The palm between the finger bases (its edge is the line y = 0 of the proximal joints),
           a smooth plate: the object rests against it when the fingertips press it down. -->
      <collision name="palm_collision">
        <pose>0 {PALM_EDGE_Y - HAND_BASE_Y - PALM_PLATE_THICKNESS / 2:.4g} 0 0 0 0</pose>
        <geometry><box><size>0.28 {PALM_PLATE_THICKNESS:.4g} 0.03</size></box></geometry>
        <drake:proximity_properties><drake:mu_dynamic>0.1</drake:mu_dynamic><drake:mu_static>0.1</drake:mu_static></drake:proximity_properties>
      </collision>
    </link>
    <joint name="hand_weld" type="fixed"><parent>world</parent><child>hand_base</child></joint>
''')
    for side, s in (("left",-1),("right",1)):
        x0 = s*b
        axis = "0 0 -1" if side=="left" else "0 0 1"
        palm = 1 if side=="left" else -1  # palmar normal x sign
        links=[("link0",L0,0.0),("link1",L1,L0),]
        for i,(nm,L,y) in enumerate(links):
            m=0.04
            A(f'''    <link name="{side}_{nm}">
      <pose>{fmt(x0, y, zf)} 0 0 0</pose>
      <inertial><pose>0 {L/2:.4g} 0 0 0 0</pose><mass>{m}</mass><inertia><ixx>{m*(L*L+0.03**2)/12:.3e}</ixx><iyy>{m*(0.02**2+0.03**2)/12:.3e}</iyy><izz>{m*(L*L+0.02**2)/12:.3e}</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
      <visual name="{side}_{nm}_visual">
        <pose>0 {L/2:.4g} 0 0 0 0</pose>
        <geometry><box><size>0.02 {L-0.004:.4g} 0.03</size></box></geometry>
        <material><diffuse>0.55 0.57 0.62 1</diffuse></material>
      </visual>
      <collision name="{side}_{nm}_collision">
        <pose>0 {L/2:.4g} 0 0 0 0</pose>
        <geometry><box><size>0.02 {L-0.004:.4g} 0.03</size></box></geometry>
        <drake:proximity_properties><drake:mu_dynamic>0.5</drake:mu_dynamic><drake:mu_static>0.5</drake:mu_static></drake:proximity_properties>
      </collision>
    </link>''')
        # tip
        cy = L_TIP
        A(f'''    <link name="{side}_tip">
      <pose>{fmt(x0, L0+L1, zf)} 0 0 0</pose>
      <inertial><pose>0 {cy:.4g} 0 0 0 0</pose><mass>0.03</mass><inertia><ixx>7.0e-6</ixx><iyy>7.0e-6</iyy><izz>1.35e-5</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
      <visual name="{side}_tip_link_visual">
        <pose>0 {cy/2:.4g} 0 0 0 0</pose>
        <geometry><box><size>0.02 {cy:.4g} 0.03</size></box></geometry>
        <material><diffuse>0.55 0.57 0.62 1</diffuse></material>
      </visual>
      <!-- The transparent PDMS cover (radius 30 mm about the module-arc centre). -->
      <visual name="{side}_tip_cover_visual">
        <pose>0 {cy:.4g} 0 0 0 0</pose>
        <geometry><cylinder><radius>{R_PAD}</radius><length>0.03</length></cylinder></geometry>
        <material><diffuse>0.0 0.8 0.9 0.45</diffuse></material>
      </visual>
      <!-- The compliant contact surface. A sphere is the robust point-contact primitive against
           the object's side; in the hand's plane (z = 70 mm) it is the 30 mm arc. -->
      <collision name="{side}_tip_collision">
        <pose>0 {cy:.4g} 0 0 0 0</pose>
        <geometry><sphere><radius>{R_PAD}</radius></sphere></geometry>
        <drake:proximity_properties>
          <drake:mu_dynamic>1.2</drake:mu_dynamic><drake:mu_static>1.2</drake:mu_static>
          <drake:point_contact_stiffness>2000</drake:point_contact_stiffness>
          <drake:hunt_crossley_dissipation>5</drake:hunt_crossley_dissipation>
          <drake:relaxation_time>0.01</drake:relaxation_time>
        </drake:proximity_properties>
      </collision>
    </link>''')
        for k,phi in enumerate(phis):
            ux = palm*np.cos(np.deg2rad(phi)); uy=np.sin(np.deg2rad(phi))
            yaw = np.arctan2(uy,ux)
            px = R_ARC*ux; py = cy + R_ARC*uy
            A(f'''    <frame name="{side}_tof{k}" attached_to="{side}_tip"><pose>{px:.6f} {py:.6f} 0 0 {np.pi/2:.9f} {yaw:.9f}</pose></frame>''')
        parents=["hand_base", f"{side}_link0", f"{side}_link1"]
        children=[f"{side}_link0", f"{side}_link1", f"{side}_tip"]
        for j in range(3):
            A(f'''    <joint name="{side}_j{j}" type="revolute">
      <parent>{parents[j]}</parent><child>{children[j]}</child>
      <axis>
        <xyz>{axis}</xyz>
        <limit><lower>0</lower><upper>{JOINT_UPPER_LIMIT!r}</upper><effort>0</effort><velocity>10</velocity></limit>
        <dynamics><damping>0.01</damping><spring_reference>-0.3</spring_reference><spring_stiffness>0.04</spring_stiffness></dynamics>
      </axis>
    </joint>''')
        A(f'''    <link name="{side}_spool">
      <pose>{fmt(x0, -0.07, zf)} 0 0 0</pose>
      <inertial><mass>0.05</mass><inertia><ixx>1e-5</ixx><iyy>1e-5</iyy><izz>2e-5</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
      <visual name="{side}_spool_visual">
        <geometry><cylinder><radius>0.01</radius><length>0.012</length></cylinder></geometry>
        <material><diffuse>0.1 0.1 0.1 1</diffuse></material>
      </visual>
      <visual name="{side}_spool_mark">
        <pose>0.006 0 0.007 0 0 0</pose>
        <geometry><box><size>0.008 0.002 0.002</size></box></geometry>
        <material><diffuse>0.9 0.9 0.9 1</diffuse></material>
      </visual>
    </link>
    <joint name="{side}_motor" type="revolute">
      <parent>world</parent><child>{side}_spool</child>
      <axis>
        <xyz>0 0 1</xyz>
        <limit><effort>4.1</effort><velocity>4.8</velocity></limit>
        <dynamics><damping>0.0</damping></dynamics>
      </axis>
    </joint>''')
        A(f'''    <drake:collision_filter_group name="{side}_finger">
      <drake:member>{side}_link0</drake:member><drake:member>{side}_link1</drake:member><drake:member>{side}_tip</drake:member><drake:member>hand_base</drake:member>
      <drake:ignored_collision_filter_group>{side}_finger</drake:ignored_collision_filter_group>
    </drake:collision_filter_group>''')
    A('''  </model>
</sdf>''')
    return "\n".join(out) + "\n"
