"""The models load through package://drake_hand/... from a built, non-editable wheel."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

CHECK = """
import sys
from drake_hand.hand.models import models_path
from drake_hand.scenario import load_scenario
from drake_hand.hand.plant import make_hand_plant
root = models_path()
assert str(root).startswith(sys.argv[1]), root
s = load_scenario()  # the default scenario, shipped as package data
plant, _, handles, _ = make_hand_plant(s)
assert plant.num_positions() == 15, plant.num_positions()
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_status_t
print("ok", root)
"""


def test_wheel_ships_models_and_loads_them(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                    str(tmp_path / "dist"), str(REPO)], check=True, timeout=600)
    (wheel,) = (tmp_path / "dist").glob("drake_hand-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for f in ("drake_hand/model_files/package.xml", "drake_hand/model_files/hand.sdf",
              "drake_hand/scenarios/default.yaml"):
        assert f in names, f
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(target), str(wheel)], check=True, timeout=600)
    # Run from an empty directory with only the installed copy on the path.
    r = subprocess.run([sys.executable, "-c", CHECK, str(target)], cwd=tmp_path,
                       env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"},
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "ok" in r.stdout
