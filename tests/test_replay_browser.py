"""The HTML replay written by `drake-hand sim`, opened in headless Chromium.

Drake's static replay renders with software WebGL there; the screenshot must show the object's
green where the object is (top-down camera) and the beams' red.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
WIDTH, HEIGHT = 1024, 768


# Appended to a copy of the replay: pause the animation and jump to its last frame, so the
# screenshot shows the end of the run without Chromium rendering every frame of the playback
# in software WebGL (8 s of virtual time took 17 s to over 2 min on these machines).
SEEK_TO_END = """<script>
(function seekToEnd() {
  const animator = viewer.animator;
  if (animator && animator.duration > 0) { animator.pause(); animator.seek(animator.duration); }
  else setTimeout(seekToEnd, 20);
})();
</script>
"""


def screenshot(html: Path, png: Path, budget_ms: int = 1500, attempts: int = 3) -> np.ndarray:
    """Headless Chromium's screenshot of the last frame of the replay `html`; a run that hangs
    is killed and retried with a fresh profile."""
    page = html.read_text()
    at_end = png.with_suffix(".html")
    cut = page.rindex("</body>")
    at_end.write_text(page[:cut] + SEEK_TO_END + page[cut:])
    for attempt in range(attempts):
        with tempfile.TemporaryDirectory() as profile:
            try:
                subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}",
                                f"--virtual-time-budget={budget_ms}",
                                f"--window-size={WIDTH},{HEIGHT}", f"--screenshot={png}",
                                at_end.resolve().as_uri()],
                               check=True, capture_output=True, timeout=60)
                break
            except subprocess.TimeoutExpired:
                if attempt == attempts - 1:
                    raise
    import matplotlib.image as mpimg

    return mpimg.imread(str(png))[..., :3]


def world_to_pixel(xy, center=(0.0, 0.06), half_height=0.2, top_bar=48):
    """Pixel (row, col) of a world point in the top-down camera (see top_down_camera)."""
    h = HEIGHT - top_bar  # the page's header bar shifts the canvas down
    scale = h / (2 * half_height)
    col = WIDTH / 2 + (xy[0] - center[0]) * scale
    row = top_bar + h / 2 - (xy[1] - center[1]) * scale
    return int(row), int(col)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (.ci/run installs it)")
def test_sim_replay_shows_object_and_beams(tmp_path):
    html = tmp_path / "replay.html"
    r = subprocess.run([sys.executable, "-m", "drake_hand.cli", "sim", "--duration", "7.5",
                        "--html", str(html)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    img = screenshot(html, tmp_path / "shot.png")
    green = (img[..., 1] > 0.55) & (img[..., 0] < 0.6) & (img[..., 2] < 0.6)
    red = (img[..., 0] > 0.8) & (img[..., 1] < 0.25) & (img[..., 2] < 0.25)
    assert red.sum() > 50, "no beam pixels"
    # The object (radius 40 mm) is where the simulation left it, near its initial pose.
    row, col = world_to_pixel((-0.045, 0.045))
    radius_px = int(0.02 / 0.4 * (HEIGHT - 48))
    patch = green[row - radius_px: row + radius_px, col - radius_px: col + radius_px]
    assert patch.mean() > 0.8, f"object colour fills {patch.mean():.0%} of its region"


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (.ci/run installs it)")
def test_trial_replay_shows_estimate_and_particles(tmp_path):
    """`drake-hand trial`'s replay: the estimate (blue, over the green truth) and the particles
    (orange, drawn above the object's top face) at the object; the free joints (magenta)."""
    html = tmp_path / "trial.html"
    r = subprocess.run([sys.executable, "-m", "drake_hand.cli", "trial", "--sensing", "fiducial",
                        "--duration", "3", "--html", str(html)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    img = screenshot(html, tmp_path / "shot.png")
    row, col = world_to_pixel((-0.045, 0.045))
    radius_px = int(0.03 / 0.4 * (HEIGHT - 48))
    patch = img[row - radius_px: row + radius_px, col - radius_px: col + radius_px]
    orange = (patch[..., 0] > 0.85) & (patch[..., 1] > 0.4) & (patch[..., 1] < 0.7) & (
        patch[..., 2] < 0.2)
    bluish = (patch[..., 2] > 0.55) & (patch[..., 0] < 0.4)
    magenta = (img[..., 0] > 0.7) & (img[..., 2] > 0.7) & (img[..., 1] < 0.3)
    assert orange.sum() >= 5, "no particle markers at the object"
    assert bluish.mean() > 0.3, f"estimate colour fills {bluish.mean():.0%} of the object region"
    assert magenta.sum() > 20, "no free-joint markers"
