"""Regenerate the lcm-gen Python modules for the drake-hand LCM types.

Run ``python -m drake_hand.hardware.lcmtypes.regenerate`` after editing a ``*.lcm`` file in this
folder. The output package ``drake_hand_lcm/`` (the ``package`` declared in the .lcm files) is
written next to the .lcm files, so the types import as
``drake_hand.hardware.lcmtypes.drake_hand_lcm.hand_status_t``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

LCM_DIR = Path(__file__).resolve().parent
PACKAGE = "drake_hand_lcm"


def lcm_files() -> list[Path]:
    """The .lcm sources, sorted by name."""
    return sorted(LCM_DIR.glob("*.lcm"))


def _lcm_gen() -> str:
    exe = Path(sys.executable).with_name("lcm-gen")
    if exe.exists():
        return str(exe)
    found = shutil.which("lcm-gen")
    if found is None:
        raise FileNotFoundError("lcm-gen not found next to the Python interpreter or on PATH")
    return found


def regenerate(ppath: Path | str | None = None) -> Path:
    """Run lcm-gen --python on every .lcm file into ``ppath`` (default: this folder).

    Returns the generated package directory ``ppath/drake_hand_lcm``.
    """
    out = Path(ppath) if ppath is not None else LCM_DIR
    out.mkdir(parents=True, exist_ok=True)
    subprocess.run([_lcm_gen(), "--python", "--ppath", str(out), *map(str, lcm_files())],
                   check=True, capture_output=True, text=True)
    return out / PACKAGE


if __name__ == "__main__":
    print(regenerate())
