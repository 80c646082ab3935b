"""One recorded episode as a self-contained HTML viewer (the page of ``dronerace replay``).

The page needs no server and no network: the episode is inlined as JSON (float arrays as
base64 little-endian float32, depth frames as base64 uint8) and drawn by the small canvas
renderer of ``replay_viewer.js`` (perspective projection, drag to orbit, wheel to zoom; no 3D
library). It shows the scene's primitives and waypoints, the trajectory coloured by speed, a
time slider and play button moving the drone, the depth frame and the AETR sticks of the
current step, and the crash point.
"""

from __future__ import annotations

import base64
import html
import json
import math
from importlib.resources import files
from pathlib import Path

import numpy as np

from dronerace.atomic import write_atomic
from dronerace.evaluate.replays import Replay

VIRIDIS_CSS = "#440154,#482878,#3e4989,#31688e,#26828e,#1f9e89,#35b779,#6ece58,#b5de2b,#fde725"
"""The speed colour scale of the viewer (matplotlib's viridis in 10 stops), for the legend."""


def write_replay_html(replay: Replay, out: Path) -> Path:
    """Write the viewer page of ``replay`` to ``out``.

    Raises:
        DroneraceError: ``out`` cannot be written (the write is atomic: a full disk leaves no
            truncated page).
    """
    return write_atomic(out, replay_page(replay), "the replay viewer")


def replay_page(replay: Replay) -> str:
    """The whole HTML page of one episode (no external resource)."""
    data = json.dumps(_page_data(replay), separators=(",", ":")).replace("</", "<\\/")
    script = files("dronerace.evaluate").joinpath("replay_viewer.js").read_text(encoding="utf-8")
    title = html.escape(f"{replay.suite} / {replay.case}: episode {replay.index} on env {replay.env}")
    outcome = html.escape(_outcome(replay))
    vmax = float(replay.speed.max()) if replay.speed.size else 0.0
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>dronerace replay: {title}</title>
<style>{_CSS}</style></head>
<body>
<h1>dronerace replay &mdash; {title}</h1>
<p>policy <code>{html.escape(replay.policy)}</code> &middot; {outcome} &middot; {replay.gates_passed} gates
passed &middot; {len(replay.actions)} steps of {replay.step_dt * 1000:.0f} ms</p>
<div id="main">
<canvas id="view"></canvas>
<div id="side">
<h2>depth camera</h2><canvas id="depth"></canvas><div id="depth-note" class="note"></div>
<h2>sticks (AETR)</h2><canvas id="sticks" width="300" height="110"></canvas>
<h2>speed colour</h2><div id="legend"></div>
<div class="note">0 &ndash; {vmax:.1f} m/s; faded: after the current step; red x: crash point</div>
<div class="note">drag: orbit &middot; wheel: zoom &middot; drone screen position <span id="drone-xy"></span></div>
</div></div>
<div id="controls"><button id="play">play</button>
<select id="rate"><option value="0.25">0.25x</option><option value="1" selected>1x</option>
<option value="4">4x</option></select>
<input id="slider" type="range" min="0" max="0" value="0" step="1">
<button id="home">reset view</button></div>
<div id="numbers"></div>
<script id="replay-data" type="application/json">{data}</script>
<script>{script}</script>
</body></html>
"""


_CSS = ("body{font-family:system-ui,sans-serif;margin:1em;color:#222}h1{font-size:1.2em}"
        "h2{font-size:0.9em;margin:0.8em 0 0.3em}#main{display:flex;gap:1em}"
        "#view{flex:1;height:560px;min-width:300px;border:1px solid #ccc;cursor:grab}"
        "#side{width:310px}#depth{width:300px;image-rendering:pixelated;border:1px solid #ccc}"
        f"#legend{{height:12px;width:300px;background:linear-gradient(to right,{VIRIDIS_CSS})}}"
        ".note{font-size:0.8em;color:#555}#controls{display:flex;gap:0.5em;margin:0.6em 0}"
        "#slider{flex:1}#numbers{font-family:monospace}code{background:#f3f3f3;padding:0 0.2em}")


def _outcome(replay: Replay) -> str:
    return replay.termination + (f" (hit {replay.crash_with})" if replay.termination == "crashed" else "")


def _page_data(r: Replay) -> dict:
    t, s = r.speed.shape
    h, w = (0, 0) if r.depth is None else r.depth.shape[1:]
    crash = r.crash_point_w.tolist() if bool(np.isfinite(r.crash_point_w).all()) else None
    return {
        "T": t, "S": s, "H": h, "W": w, "step_dt": r.step_dt, "outcome": _outcome(r),
        "pos_w": _b64(r.pos_w, np.float32), "quat_w": _b64(r.quat_w, np.float32),
        "speed": _b64(r.speed, np.float32), "actions": _b64(r.actions, np.float32),
        "gates": _b64(r.gates, np.int32), "depth": None if r.depth is None else _b64(r.depth, np.uint8),
        "crash_point_w": crash, "ground_z": r.ground_z if math.isfinite(r.ground_z) else None,
        "prims": [{"k": int(k), "p": p.tolist(), "q": q.tolist(), "s": sz.tolist(), "tag": int(tag)}
                  for k, p, q, sz, tag in zip(r.prim_kind, r.prim_pos_w, r.prim_quat_w, r.prim_size, r.prim_tag)],
        "waypoints": [{"p": p.tolist(), "q": q.tolist(), "size": sz.tolist(), "gate": bool(g)}
                      for p, q, sz, g in zip(r.wp_pos_w, r.wp_quat_w, r.wp_size, r.wp_gate)],
    }


def _b64(x: np.ndarray, dtype: type) -> str:
    return base64.b64encode(np.ascontiguousarray(x, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()).decode("ascii")
