"""A legend for a trial's Meshcat replay page: what each colour means, and the trial's result.

`with_legend(html, result)` puts a fixed box in the page's corner (the replay's own animation
is untouched): the layers' colours (the same constants the visualizers draw with) and, when a
trial result is given, its sensing mode, seed, outcome and errors.
"""

from __future__ import annotations

import html as _html


def _css(rgba) -> str:
    r, g, b = (round(255 * v) for v in (rgba.r(), rgba.g(), rgba.b()))
    return f"rgb({r},{g},{b})"


def legend_items() -> list[tuple[str, str]]:
    from pydrake.geometry import Rgba

    from drake_hand.control.visualization import BRAKED_JOINT_RGBA, FREE_JOINT_RGBA
    from drake_hand.hand.models import OBJECT_RGBA
    from drake_hand.station.visualization import (
        BEAM_RGBA, ESTIMATE_RGBA, GOAL_RGBA, PARTICLE_RGBA)

    return [
        (_css(Rgba(*OBJECT_RGBA)), "object, ground truth"),
        (_css(ESTIMATE_RGBA), "object, estimate (particle filter)"),
        (_css(PARTICLE_RGBA), "particles"),
        (_css(GOAL_RGBA), "goal"),
        (_css(BEAM_RGBA), "ToF beams (module to hit point)"),
        (_css(FREE_JOINT_RGBA), "free joints (brake off)"),
        (_css(BRAKED_JOINT_RGBA), "braked joints"),
    ]


def with_legend(page: str, result: dict | None = None) -> str:
    """`page` (Meshcat's StaticHtml) with the legend box added before </body>."""
    esc = _html.escape
    rows = "".join(f'<div><span style="display:inline-block;width:12px;height:12px;'
                   f'background:{c};margin-right:6px"></span>{esc(label)}</div>'
                   for c, label in legend_items())
    info = ""
    if result is not None:
        def f(key, unit, fmt="{:.1f}"):
            v = result.get(key)
            return "n/a" if v is None else fmt.format(v) + unit

        info = (f"<hr><div>{esc(str(result.get('sensing')))}, seed {esc(str(result.get('seed')))}"
                f" ({esc(str(result.get('seed_set', '')))}): "
                f"{'success' if result.get('success') else 'no success'}</div>"
                f"<div>avg pose error {f('avg_pose_error_mm', ' mm')}; final goal distance "
                f"{f('final_goal_distance_mm', ' mm')}; execution time "
                f"{f('execution_time_s', ' s')} from first contact at "
                f"{f('first_contact_time_s', ' s')}</div>")
    box = ('<div id="drake-hand-legend" style="position:fixed;left:8px;bottom:8px;z-index:10;'
           'background:rgba(255,255,255,0.85);font:12px sans-serif;padding:6px 8px;'
           f'border:1px solid #999;max-width:360px">{rows}{info}'
           '<div style="color:#666">Play the animation from the Meshcat controls.</div></div>')
    i = page.rfind("</body>")
    return page[:i] + box + page[i:] if i >= 0 else page + box
