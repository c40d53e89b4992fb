"""Writes models/hand.sdf (run: python models/generate_hand_sdf.py): `drake_hand.hand.hand_sdf`
with the default fingertip layout (the hand's dimensions are that module's constants, the
module-arc tilt and spacing the `FingertipConfig` defaults in drake_hand/scenario.py;
docs/hand_design.md explains them). `python models/generate_hand_sdf.py OUT.sdf` writes
elsewhere (tests/test_task_feasibility.py checks that the committed file is this output)."""
import sys
from pathlib import Path

from drake_hand.hand.hand_sdf import hand_sdf

Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).with_name("hand.sdf")).write_text(
    hand_sdf())
