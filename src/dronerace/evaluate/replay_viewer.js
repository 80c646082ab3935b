// dronerace replay viewer: a small canvas-2D 3D renderer (perspective projection, drag to orbit,
// wheel to zoom) of one recorded episode. No library, no network. The data sits in the page as
// JSON (#replay-data); float arrays are little-endian float32, base64. World frame: z up, m.
// Test hooks: the URL fragment #t=K (step K, or "end") sets the slider; #drone-xy shows the
// drone's screen position; body[data-ready] is set after the first frame is drawn.
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("replay-data").textContent);
  const bytes = (s) => Uint8Array.from(atob(s), (c) => c.charCodeAt(0));
  const f32 = (s) => new Float32Array(bytes(s).buffer);
  const T = D.T, S = D.S;
  const pos = f32(D.pos_w), quat = f32(D.quat_w), speed = f32(D.speed), act = f32(D.actions);
  const gates = new Int32Array(bytes(D.gates).buffer);
  const depth = D.depth ? bytes(D.depth) : null;
  const TAG_COLOURS = ["#d62728", "#2ca02c", "#7f7f7f", "#9467bd", "#8c564b"]; // gate tree wall orbit track
  const VIRIDIS = ["#440154", "#482878", "#3e4989", "#31688e", "#26828e", "#1f9e89", "#35b779",
                   "#6ece58", "#b5de2b", "#fde725"];

  const view = document.getElementById("view"), ctx = view.getContext("2d");
  const slider = document.getElementById("slider"), play = document.getElementById("play");
  slider.max = String(T - 1);

  // ---- 3D math: vectors as [x, y, z], quaternions (w, x, y, z) body -> world
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  function rotate(q, v) {
    const u = [q[1], q[2], q[3]], t = cross(u, v).map((x) => 2 * x), c = cross(u, t);
    return [v[0] + q[0] * t[0] + c[0], v[1] + q[0] * t[1] + c[1], v[2] + q[0] * t[2] + c[2]];
  }
  const local = (p, q, v) => { const r = rotate(q, v); return [p[0] + r[0], p[1] + r[1], p[2] + r[2]]; };
  const at = (arr, i, n) => Array.from(arr.subarray(i * n, i * n + n));

  // ---- camera: orbit (yaw, pitch, dist) around a target; fitted to the trajectory and the gates
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const grow = (p) => { for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); } };
  for (let i = 0; i < T * S; i++) grow(at(pos, i, 3));
  D.waypoints.forEach((w) => grow(w.p));
  const centre = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
  const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 2);
  const home = { yaw: -2.2, pitch: 0.6, dist: 1.1 * extent, target: centre };
  const cam = Object.assign({}, home);
  let eye, right, up, fwd, focal, cx, cy;
  const NEAR = 0.05;

  function setupCamera() {
    const cp = Math.cos(cam.pitch);
    eye = [cam.target[0] + cam.dist * cp * Math.cos(cam.yaw), cam.target[1] + cam.dist * cp * Math.sin(cam.yaw),
           cam.target[2] + cam.dist * Math.sin(cam.pitch)];
    fwd = norm(sub(cam.target, eye));
    right = norm(cross(fwd, [0, 0, 1]));
    up = cross(right, fwd);
    cx = view.width / 2; cy = view.height / 2;
    focal = view.height / (2 * Math.tan(Math.PI / 6)); // 60 deg vertical field of view
  }
  const toCam = (p) => { const d = sub(p, eye); return [dot(d, right), dot(d, up), dot(d, fwd)]; };
  const toScreen = (c) => [cx + focal * c[0] / c[2], cy - focal * c[1] / c[2]];
  function project(p) { const c = toCam(p); return c[2] > NEAR ? toScreen(c) : null; }
  // a 3D segment into the current path, clipped at the near plane
  function seg(a, b) {
    let ca = toCam(a), cb = toCam(b);
    if (ca[2] <= NEAR && cb[2] <= NEAR) return;
    if (ca[2] <= NEAR || cb[2] <= NEAR) {
      const s = (NEAR - ca[2]) / (cb[2] - ca[2]), m = [0, 1, 2].map((k) => ca[k] + s * (cb[k] - ca[k]));
      if (ca[2] <= NEAR) ca = m; else cb = m;
    }
    const sa = toScreen(ca), sb = toScreen(cb);
    ctx.moveTo(sa[0], sa[1]); ctx.lineTo(sb[0], sb[1]);
  }
  function polyline(points, closed) {
    for (let i = 0; i + 1 < points.length; i++) seg(points[i], points[i + 1]);
    if (closed) seg(points[points.length - 1], points[0]);
  }
  const ring = (p, q, r, z, n) => Array.from({ length: n }, (_, i) =>
    local(p, q, [r * Math.cos(2 * Math.PI * i / n), r * Math.sin(2 * Math.PI * i / n), z]));

  // ---- scene: ground grid, primitives (kinds: 0 box, 1 capsule, 2 cylinder, 3 sphere), waypoints
  function drawGround() {
    if (D.ground_z === null) return;
    const step = Math.pow(10, Math.floor(Math.log10(extent / 2))), z = D.ground_z;
    const x0 = Math.floor((lo[0] - 0.2 * extent) / step) * step, x1 = hi[0] + 0.2 * extent;
    const y0 = Math.floor((lo[1] - 0.2 * extent) / step) * step, y1 = hi[1] + 0.2 * extent;
    ctx.beginPath();
    for (let x = x0; x <= x1; x += step) seg([x, y0, z], [x, y1, z]);
    for (let y = y0; y <= y1; y += step) seg([x0, y, z], [x1, y, z]);
    ctx.strokeStyle = "#dddddd"; ctx.lineWidth = 1; ctx.stroke();
  }
  function drawPrim(pr) {
    const p = pr.p, q = pr.q, s = pr.s;
    ctx.beginPath();
    if (pr.k === 0) {
      const c = [];
      for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) c.push(local(p, q, [sx * s[0], sy * s[1], sz * s[2]]));
      for (const [i, j] of [[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7], [0, 4], [1, 5], [2, 6], [3, 7]]) seg(c[i], c[j]);
    } else if (pr.k === 1 || pr.k === 2) {
      const r = s[0], h = s[1], bottom = ring(p, q, r, -h, 16), top = ring(p, q, r, h, 16);
      polyline(bottom, true); polyline(top, true);
      for (let i = 0; i < 16; i += 4) seg(bottom[i], top[i]);
      if (pr.k === 1) { polyline(ring(p, q, 0.7 * r, -h - 0.7 * r, 12), true); polyline(ring(p, q, 0.7 * r, h + 0.7 * r, 12), true); }
    } else if (pr.k === 3) {
      const c = toCam(p);
      if (c[2] > NEAR) { const sc = toScreen(c); ctx.moveTo(sc[0] + focal * s[0] / c[2], sc[1]); ctx.arc(sc[0], sc[1], focal * s[0] / c[2], 0, 2 * Math.PI); }
    }
    ctx.strokeStyle = TAG_COLOURS[pr.tag] || "#000000"; ctx.lineWidth = 1; ctx.stroke();
  }
  function drawWaypoints(step) {
    D.waypoints.forEach((w, i) => {
      const hw = w.size[0] / 2, hh = w.size[1] / 2;
      ctx.beginPath();
      polyline([[0, hw, hh], [0, -hw, hh], [0, -hw, -hh], [0, hw, -hh]].map((v) => local(w.p, w.q, v)), true);
      const passed = i <= gates[step];  // waypoint 0 is the start
      ctx.strokeStyle = passed ? "#1f77b4" : "#ff7f0e"; ctx.lineWidth = w.gate ? 2.5 : 1.2;
      ctx.setLineDash(w.gate ? [] : [4, 3]); ctx.stroke(); ctx.setLineDash([]);
      const c = project(w.p);
      if (c) { ctx.fillStyle = "#555555"; ctx.font = "11px sans-serif"; ctx.fillText(String(i), c[0] + 4, c[1] - 4); }
    });
  }

  // ---- trajectory coloured by speed (faded after the current step), crash point, drone
  let vmax = 1e-3;
  for (const v of speed) vmax = Math.max(vmax, v);
  function drawTrajectory(step) {
    const now = (step + 1) * S - 1;
    for (const past of [false, true]) {
      const bins = VIRIDIS.map(() => []);
      for (let i = 1; i < T * S; i++) {
        if ((i <= now) !== past) continue;
        bins[Math.min(VIRIDIS.length - 1, Math.floor(VIRIDIS.length * speed[i] / vmax))].push(i);
      }
      ctx.globalAlpha = past ? 1.0 : 0.25; ctx.lineWidth = past ? 2.5 : 1.5;
      bins.forEach((ids, b) => {
        ctx.beginPath();
        for (const i of ids) seg(at(pos, i - 1, 3), at(pos, i, 3));
        ctx.strokeStyle = VIRIDIS[b]; ctx.stroke();
      });
    }
    ctx.globalAlpha = 1.0;
  }
  function drawCross(p, colour, size) {
    const c = project(p);
    if (!c) return;
    ctx.beginPath();
    ctx.moveTo(c[0] - size, c[1] - size); ctx.lineTo(c[0] + size, c[1] + size);
    ctx.moveTo(c[0] + size, c[1] - size); ctx.lineTo(c[0] - size, c[1] + size);
    ctx.strokeStyle = colour; ctx.lineWidth = 3; ctx.stroke();
  }
  function drawDrone(step) {
    const i = (step + 1) * S - 1, p = at(pos, i, 3), q = at(quat, i, 4);
    const arm = Math.max(0.5, 0.02 * extent);
    ctx.beginPath(); seg(local(p, q, [-arm, -arm, 0]), local(p, q, [arm, arm, 0])); seg(local(p, q, [-arm, arm, 0]), local(p, q, [arm, -arm, 0]));
    ctx.strokeStyle = "#000000"; ctx.lineWidth = 2; ctx.stroke();
    ctx.beginPath(); seg(p, local(p, q, [2 * arm, 0, 0])); ctx.strokeStyle = "#e41a1c"; ctx.lineWidth = 3; ctx.stroke();
    ctx.beginPath(); seg(p, local(p, q, [0, 0, arm])); ctx.strokeStyle = "#377eb8"; ctx.lineWidth = 2; ctx.stroke();
    const c = project(p);
    if (c) {
      ctx.beginPath(); ctx.arc(c[0], c[1], 5, 0, 2 * Math.PI); ctx.fillStyle = "#000000"; ctx.fill();
      document.getElementById("drone-xy").textContent = c[0].toFixed(1) + "," + c[1].toFixed(1);
    } else {
      document.getElementById("drone-xy").textContent = "behind the camera";
    }
  }

  // ---- side panels: depth frame, sticks, numbers
  function drawDepth(step) {
    const canvas = document.getElementById("depth"), note = document.getElementById("depth-note");
    if (!depth) { canvas.style.display = "none"; note.textContent = "no depth camera in this env"; return; }
    canvas.width = D.W; canvas.height = D.H;
    const dctx = canvas.getContext("2d"), img = dctx.createImageData(D.W, D.H), n = D.W * D.H;
    for (let k = 0; k < n; k++) {
      const g = 255 - depth[step * n + k];
      img.data[4 * k] = g; img.data[4 * k + 1] = g; img.data[4 * k + 2] = g; img.data[4 * k + 3] = 255;
    }
    dctx.putImageData(img, 0, 0);
    note.textContent = D.W + " x " + D.H + " px, near = bright, max range = black";
  }
  function drawSticks(step) {
    const canvas = document.getElementById("sticks"), sctx = canvas.getContext("2d");
    const w = canvas.width, h = canvas.height, names = ["A roll", "E pitch", "T throttle", "R yaw"];
    sctx.clearRect(0, 0, w, h);
    sctx.font = "12px sans-serif";
    names.forEach((name, k) => {
      const v = act[step * 4 + k], y = 8 + k * 26, x0 = 80, half = (w - x0 - 10) / 2;
      sctx.fillStyle = "#eeeeee"; sctx.fillRect(x0, y, 2 * half, 16);
      sctx.fillStyle = "#1f77b4";
      sctx.fillRect(v >= 0 ? x0 + half : x0 + half + v * half, y, Math.abs(v) * half, 16);
      sctx.fillStyle = "#333333"; sctx.fillRect(x0 + half, y - 2, 1, 20);
      sctx.fillText(name, 4, y + 12); sctx.fillText(v.toFixed(2), x0 + 2 * half - 34, y + 12);
    });
  }
  function drawNumbers(step) {
    const i = (step + 1) * S - 1, last = step === T - 1;
    document.getElementById("numbers").textContent =
      "t = " + ((step + 1) * D.step_dt).toFixed(2) + " s (step " + (step + 1) + " / " + T + ")" +
      " \u00b7 speed " + speed[i].toFixed(1) + " m/s (" + (3.6 * speed[i]).toFixed(0) + " km/h)" +
      " \u00b7 gates passed " + gates[step] + (last ? " \u00b7 end: " + D.outcome : "");
  }

  // ---- frame, slider, play, orbit and zoom
  let step = 0, pending = false;
  function draw() {
    pending = false;
    view.width = view.clientWidth; view.height = view.clientHeight;
    setupCamera();
    ctx.fillStyle = "#ffffff"; ctx.fillRect(0, 0, view.width, view.height);
    drawGround();
    D.prims.forEach(drawPrim);
    drawWaypoints(step);
    drawTrajectory(step);
    if (D.crash_point_w) drawCross(D.crash_point_w, "#e41a1c", 9);
    drawDrone(step);
    drawDepth(step); drawSticks(step); drawNumbers(step);
    document.body.dataset.step = String(step);
  }
  const redraw = () => { if (!pending) { pending = true; requestAnimationFrame(draw); } };
  function setStep(k) { step = Math.max(0, Math.min(T - 1, k)); slider.value = String(step); redraw(); }
  slider.addEventListener("input", () => setStep(parseInt(slider.value, 10)));

  let playing = false, last = 0, carry = 0;
  function tick(now) {
    if (!playing) return;
    carry += (now - last) / 1000 * parseFloat(document.getElementById("rate").value); last = now;
    const steps = Math.floor(carry / D.step_dt);
    carry -= steps * D.step_dt;
    if (steps) setStep(step + steps);
    if (step >= T - 1) { playing = false; play.textContent = "play"; return; }
    requestAnimationFrame(tick);
  }
  play.addEventListener("click", () => {
    playing = !playing; play.textContent = playing ? "pause" : "play";
    if (playing) { if (step >= T - 1) setStep(0); last = performance.now(); carry = 0; requestAnimationFrame(tick); }
  });
  document.getElementById("home").addEventListener("click", () => { Object.assign(cam, home); redraw(); });

  let drag = null;
  view.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    cam.yaw -= 0.008 * (e.clientX - drag[0]);
    cam.pitch = Math.max(-1.55, Math.min(1.55, cam.pitch + 0.008 * (e.clientY - drag[1])));
    drag = [e.clientX, e.clientY]; redraw();
  });
  view.addEventListener("wheel", (e) => { e.preventDefault(); cam.dist *= Math.exp(0.001 * e.deltaY); redraw(); },
                        { passive: false });
  window.addEventListener("resize", redraw);

  function fromFragment() {
    const m = /(?:^#|&)t=(end|\d+)/.exec(window.location.hash);
    if (m) step = m[1] === "end" ? T - 1 : Math.min(T - 1, parseInt(m[1], 10));
    slider.value = String(step);
  }
  window.addEventListener("hashchange", () => { fromFragment(); redraw(); });
  fromFragment();
  draw();
  document.body.dataset.ready = "1";
})();
