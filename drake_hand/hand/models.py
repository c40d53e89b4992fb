"""Model files: the `drake_hand` package (models/package.xml) and the scenario's object.

The hand and table are static SDF files found through `package://drake_hand/...`; the object is
generated from the scenario (shape, size, mass), because its shape is an experiment parameter.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from pydrake.multibody.parsing import Parser

from drake_hand.scenario import Box, Capsule, Cylinder, ObjectConfig, Sphere

HAND_URL = "package://drake_hand/hand.sdf"
TABLE_URL = "package://drake_hand/table.sdf"

# Radius (m) of the small contact spheres under the object that rest on the table: a flat base
# on a plane is a degenerate point contact, four feet are not.
_FOOT_RADIUS = 0.004
# The object's side collision geometry stops this far (m) above the feet's lowest point, so
# that only the feet touch the table.
_SIDE_CLEARANCE = 0.003


def models_path() -> Path:
    """The directory that holds package.xml: models/ in a checkout (editable install), or the
    `drake_hand.model_files` package data in a built wheel."""
    checkout = Path(__file__).resolve().parent.parent / "models"
    if (checkout / "package.xml").is_file():
        return checkout
    return Path(str(files("drake_hand.model_files") / "package.xml")).parent


def make_parser(plant, scene_graph=None) -> Parser:
    """A Parser whose package map knows `drake_hand`."""
    parser = Parser(plant, scene_graph) if scene_graph is not None else Parser(plant)
    parser.package_map().AddPackageXml(str(models_path() / "package.xml"))
    return parser


OBJECT_RGBA = (0.1, 0.75, 0.2, 1.0)  # the ground-truth object is drawn green


def object_geometry(shape):
    """The pydrake Shape of a scenario object shape (object frame at its centre)."""
    from pydrake.geometry import Box as DBox
    from pydrake.geometry import Capsule as DCapsule
    from pydrake.geometry import Cylinder as DCylinder
    from pydrake.geometry import Sphere as DSphere

    if isinstance(shape, Cylinder):
        return DCylinder(shape.radius, shape.height)
    if isinstance(shape, Box):
        return DBox(*shape.size)
    if isinstance(shape, Sphere):
        return DSphere(shape.radius)
    if isinstance(shape, Capsule):
        return DCapsule(shape.radius, shape.length)
    raise TypeError(f"unknown object shape {shape!r}")


def object_half_height(shape) -> float:
    """Half the object's extent along z (m): the height of its centre above the table."""
    if isinstance(shape, Cylinder):
        return shape.height / 2
    if isinstance(shape, Box):
        return shape.size[2] / 2
    if isinstance(shape, Sphere):
        return shape.radius
    if isinstance(shape, Capsule):
        return shape.length / 2 + shape.radius
    raise TypeError(f"unknown object shape {shape!r}")


def _geometry_xml(shape, shrink_z: float = 0.0) -> str:
    if isinstance(shape, Cylinder):
        return (f"<cylinder><radius>{shape.radius}</radius>"
                f"<length>{shape.height - shrink_z}</length></cylinder>")
    if isinstance(shape, Box):
        sx, sy, sz = shape.size
        return f"<box><size>{sx} {sy} {sz - shrink_z}</size></box>"
    if isinstance(shape, Sphere):
        return f"<sphere><radius>{shape.radius}</radius></sphere>"
    if isinstance(shape, Capsule):
        return f"<capsule><radius>{shape.radius}</radius><length>{shape.length}</length></capsule>"
    raise TypeError(f"unknown object shape {shape!r}")


def _inertia_xml(shape, mass: float) -> str:
    if isinstance(shape, Cylinder):
        r, h = shape.radius, shape.height
        ixx = mass * (3 * r * r + h * h) / 12
        izz = mass * r * r / 2
    elif isinstance(shape, Box):
        sx, sy, sz = shape.size
        ixx = mass * (sy * sy + sz * sz) / 12
        izz = mass * (sx * sx + sy * sy) / 12
        iyy = mass * (sx * sx + sz * sz) / 12
        return (f"<ixx>{ixx}</ixx><iyy>{iyy}</iyy><izz>{izz}</izz>"
                "<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz>")
    elif isinstance(shape, Sphere):
        ixx = izz = 2 * mass * shape.radius ** 2 / 5
    else:  # Capsule, approximated as a cylinder of its full length
        r, h = shape.radius, shape.length + 2 * shape.radius
        ixx = mass * (3 * r * r + h * h) / 12
        izz = mass * r * r / 2
    return (f"<ixx>{ixx}</ixx><iyy>{ixx}</iyy><izz>{izz}</izz>"
            "<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz>")


def _footprint_radius(shape) -> float:
    if isinstance(shape, Box):
        return 0.8 * min(shape.size[0], shape.size[1]) / 2
    return 0.8 * shape.radius


def object_sdf(cfg: ObjectConfig, rgba=OBJECT_RGBA, name: str = "object",
               collision: bool = True, feet: bool = True) -> str:
    """SDF text of the object: a body named `object` with its centre at the shape's centre.

    The visual (illustration + perception roles: the ToF beams hit it) is the full shape; the
    collision geometry is the shape, shortened by a few mm at the bottom for flat-bottomed
    shapes, plus four feet that rest on the table (`feet=False`: the full shape only, for an
    object held in the table plane by a planar joint).
    """
    shape = cfg.shape
    h = object_half_height(shape)
    color = " ".join(str(c) for c in rgba)
    mu = cfg.mu_fingertip
    collisions = ""
    if collision:
        flat = feet and isinstance(shape, (Cylinder, Box))
        shrink = _SIDE_CLEARANCE + 2 * _FOOT_RADIUS if flat else 0.0
        side_pose = f"0 0 {shrink / 2} 0 0 0"
        collisions = f"""
      <collision name="{name}_side">
        <pose>{side_pose}</pose>
        <geometry>{_geometry_xml(shape, shrink)}</geometry>
        <drake:proximity_properties><drake:mu_dynamic>{mu}</drake:mu_dynamic><drake:mu_static>{mu}</drake:mu_static></drake:proximity_properties>
      </collision>"""
        if flat:
            rf = _footprint_radius(shape)
            for i, (cx, cy) in enumerate(((1, 0), (0, 1), (-1, 0), (0, -1))):
                collisions += f"""
      <collision name="{name}_foot{i}">
        <pose>{rf * cx} {rf * cy} {-h + _FOOT_RADIUS} 0 0 0</pose>
        <geometry><sphere><radius>{_FOOT_RADIUS}</radius></sphere></geometry>
        <drake:proximity_properties><drake:mu_dynamic>{cfg.mu_table}</drake:mu_dynamic><drake:mu_static>{cfg.mu_table}</drake:mu_static></drake:proximity_properties>
      </collision>"""
    return f"""<?xml version="1.0"?>
<sdf version="1.9">
  <model name="{name}">
    <link name="{name}">
      <inertial><mass>{cfg.mass}</mass><inertia>{_inertia_xml(shape, cfg.mass)}</inertia></inertial>
      <visual name="{name}_visual">
        <geometry>{_geometry_xml(shape)}</geometry>
        <material><diffuse>{color}</diffuse></material>
      </visual>{collisions}
    </link>
  </model>
</sdf>
"""
