// latent-dmp movement viewer.
//
// Reads the scene (JSON in #scene-data), draws the movements of the visible clips in a 3-D
// view with an orbiting perspective camera, and the latent space in a 2-D plot. Vanilla
// JavaScript, no dependencies, no network access.
"use strict";

(function () {
  // ---------------------------------------------------------------------------------------
  // Status and error reporting: the page is "ok" once the first frame is drawn; any error is
  // shown in the header and listed in #errors (read by the headless browser check).

  const statusNode = document.getElementById("status");
  const errorList = document.getElementById("errors");
  let failed = false;

  function setStatus(state, message) {
    document.body.dataset.status = state;
    statusNode.textContent = message;
    statusNode.className = "status " + state;
  }

  function reportError(message) {
    failed = true;
    setStatus("error", "error: " + message);
    const item = document.createElement("li");
    item.textContent = message;
    errorList.appendChild(item);
  }

  window.addEventListener("error", (event) => reportError(String(event.message)));
  window.addEventListener("unhandledrejection", (event) => reportError(String(event.reason)));

  // ---------------------------------------------------------------------------------------
  // Scene data.

  let scene;
  try {
    scene = JSON.parse(document.getElementById("scene-data").textContent);
  } catch (error) {
    reportError("cannot read the scene: " + error.message);
    return;
  }
  if (scene === null || typeof scene !== "object") {
    reportError("the page holds no scene");
    return;
  }

  const GROUPS = ["demonstration", "generated", "ground truth"];
  const clips = Array.isArray(scene.clips) ? scene.clips : [];
  const bones = (Array.isArray(scene.bones) ? scene.bones : []).filter(
    (b) => Array.isArray(b) && Number.isInteger(b[0]) && Number.isInteger(b[1])
  );
  const isArm = scene.kind === "arm";
  const latent = scene.latent && Array.isArray(scene.latent.points) ? scene.latent : null;

  function isPoint3(p) {
    return Array.isArray(p) && p.length === 3 && p.every(Number.isFinite);
  }

  function isPoint2(p) {
    return Array.isArray(p) && p.length === 2 && p.every(Number.isFinite);
  }

  function clipFrames(clip) {
    return Array.isArray(clip.frames) ? clip.frames : [];
  }

  function clipFps(clip) {
    return Number.isFinite(clip.fps) && clip.fps > 0 ? clip.fps : 30;
  }

  function clipDuration(clip) {
    return Math.max(0, clipFrames(clip).length - 1) / clipFps(clip);
  }

  // ---------------------------------------------------------------------------------------
  // Colours: each group has its own family; demonstrations linked to latent sequences share
  // the sequence's colour in the latent plot.

  const PALETTES = {
    demonstration: ["#1f77b4", "#2ca02c", "#17becf", "#9467bd", "#8c564b", "#3b528b", "#5e8c31", "#0e6f8a"],
    generated: ["#d62728", "#ff7f0e", "#e377c2", "#bcbd22", "#b5495b", "#c96b00"],
    "ground truth": ["#303030", "#707070", "#505050"],
  };
  const SEQUENCE_PALETTE = PALETTES.demonstration;

  const groupCounters = {};
  clips.forEach((clip, index) => {
    const group = GROUPS.includes(clip.group) ? clip.group : "demonstration";
    const palette = PALETTES[group];
    const k = groupCounters[group] || 0;
    groupCounters[group] = k + 1;
    clip.index = index;
    clip.groupKey = group;
    clip.color = palette[k % palette.length];
    clip.dashed = group === "ground truth";
    if (clip.latent_track && clip.latent_track.kind === "sequence" && group === "demonstration") {
      clip.color = SEQUENCE_PALETTE[clip.latent_track.index % SEQUENCE_PALETTE.length];
    }
  });

  function sequenceColor(s) {
    const linked = clips.find(
      (c) => c.latent_track && c.latent_track.kind === "sequence" && c.latent_track.index === s
    );
    return linked ? linked.color : SEQUENCE_PALETTE[s % SEQUENCE_PALETTE.length];
  }

  function trajectoryColor(k) {
    const linked = clips.find(
      (c) => c.latent_track && c.latent_track.kind === "trajectory" && c.latent_track.index === k
    );
    return linked ? linked.color : PALETTES.generated[k % PALETTES.generated.length];
  }

  // ---------------------------------------------------------------------------------------
  // Scene bounds: orbit target, ground plane and grid.

  const bounds = { min: [Infinity, Infinity, Infinity], max: [-Infinity, -Infinity, -Infinity] };
  for (const clip of clips) {
    for (const frame of clipFrames(clip)) {
      if (!Array.isArray(frame)) continue;
      for (const p of frame) {
        if (!isPoint3(p)) continue;
        for (let a = 0; a < 3; a++) {
          bounds.min[a] = Math.min(bounds.min[a], p[a]);
          bounds.max[a] = Math.max(bounds.max[a], p[a]);
        }
      }
    }
  }
  const obstacles = Array.isArray(scene.obstacles) ? scene.obstacles : [];
  const paths = Array.isArray(scene.paths) ? scene.paths : [];
  for (const o of obstacles) {
    if (!Array.isArray(o) || !isPoint3(o[0]) || !Number.isFinite(o[1])) continue;
    for (let a = 0; a < 3; a++) {
      bounds.min[a] = Math.min(bounds.min[a], o[0][a] - o[1]);
      bounds.max[a] = Math.max(bounds.max[a], o[0][a] + o[1]);
    }
  }
  if (!Number.isFinite(bounds.min[0])) {
    bounds.min = [-0.5, 0, -0.5];
    bounds.max = [0.5, 1, 0.5];
  }
  const center = [0, 1, 2].map((a) => 0.5 * (bounds.min[a] + bounds.max[a]));
  const extent = Math.max(1e-3, ...[0, 1, 2].map((a) => bounds.max[a] - bounds.min[a]));
  const groundY = bounds.min[1];

  // A 1-2-5 step near `x`.
  function niceStep(x) {
    const magnitude = Math.pow(10, Math.floor(Math.log10(x)));
    const r = x / magnitude;
    return magnitude * (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10);
  }

  const gridStep = niceStep(extent / 8);
  const gridHalf = gridStep * Math.ceil((0.5 * extent) / gridStep + 2);
  const gridCenter = [
    gridStep * Math.round(center[0] / gridStep),
    gridStep * Math.round(center[2] / gridStep),
  ];

  // ---------------------------------------------------------------------------------------
  // Camera: orbit about `target` by yaw (about Y) and pitch (about X), pinhole projection.

  const FOV = (50 * Math.PI) / 180;
  const defaultCamera = () => ({
    yaw: 0.9,
    pitch: 0.25,
    distance: (0.5 * extent) / Math.tan(FOV / 2) + 0.6 * extent,
    target: center.slice(),
  });
  let camera = defaultCamera();

  // World point -> camera coordinates [right, up, depth]. The camera sits at distance d from
  // the target in direction (sin ψ cos φ, sin φ, cos ψ cos φ) and looks at it; right, up and
  // the direction back to the camera form a right-handed frame, so the view is not mirrored.
  function toCamera(p) {
    const x = p[0] - camera.target[0];
    const y = p[1] - camera.target[1];
    const z = p[2] - camera.target[2];
    const cy = Math.cos(camera.yaw);
    const sy = Math.sin(camera.yaw);
    const cp = Math.cos(camera.pitch);
    const sp = Math.sin(camera.pitch);
    const x1 = cy * x - sy * z;
    const z1 = sy * x + cy * z;
    return [x1, cp * y - sp * z1, camera.distance - (sp * y + cp * z1)];
  }

  // ---------------------------------------------------------------------------------------
  // Canvases (sized in CSS pixels, drawn at device resolution).

  const canvas3d = document.getElementById("view3d");
  const ctx3d = canvas3d.getContext("2d");
  const canvasLatent = document.getElementById("latent");
  const ctxLatent = canvasLatent.getContext("2d");

  function fitCanvas(canvas, context) {
    const ratio = window.devicePixelRatio || 1;
    const width = Math.max(1, canvas.clientWidth);
    const height = Math.max(1, canvas.clientHeight);
    if (canvas.width !== Math.round(width * ratio) || canvas.height !== Math.round(height * ratio)) {
      canvas.width = Math.round(width * ratio);
      canvas.height = Math.round(height * ratio);
    }
    context.setTransform(ratio, 0, 0, ratio, 0, 0);
    return { width, height };
  }

  // ---------------------------------------------------------------------------------------
  // Playback state.

  const state = {
    time: 0,
    playing: true,
    visible: new Set(),
    lastTick: null,
    dirty: true,
  };

  function visibleClips() {
    return clips.filter((c) => state.visible.has(c.index));
  }

  function totalDuration() {
    const shown = visibleClips();
    const pool = shown.length > 0 ? shown : clips;
    return pool.reduce((d, c) => Math.max(d, clipDuration(c)), 0);
  }

  function frameIndex(clip, time) {
    const n = clipFrames(clip).length;
    if (n === 0) return -1;
    return Math.min(n - 1, Math.max(0, Math.floor(time * clipFps(clip) + 1e-9)));
  }

  // Phase in [0, 1] of the clip's current frame.
  function framePhase(clip, time) {
    const n = clipFrames(clip).length;
    return n > 1 ? frameIndex(clip, time) / (n - 1) : 0;
  }

  // ---------------------------------------------------------------------------------------
  // 3-D drawing.

  const NEAR = 1e-3;

  // Clips a camera-space segment against the near plane; null if entirely behind it.
  function clipSegment(a, b) {
    const near = NEAR * camera.distance;
    if (a[2] < near && b[2] < near) return null;
    if (a[2] >= near && b[2] >= near) return [a, b];
    const t = (near - a[2]) / (b[2] - a[2]);
    const cut = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), near];
    return a[2] < near ? [cut, b] : [a, cut];
  }

  function makeProjector(width, height) {
    const focal = (0.5 * Math.min(width, height)) / Math.tan(FOV / 2);
    return {
      focal,
      project: (c) => [width / 2 + (focal * c[0]) / c[2], height / 2 - (focal * c[1]) / c[2]],
    };
  }

  function drawGrid(ctx, projector) {
    ctx.lineWidth = 1;
    const lines = Math.round(gridHalf / gridStep);
    for (let i = -lines; i <= lines; i++) {
      const major = i === 0;
      ctx.strokeStyle = major ? "#b4b4ae" : "#dcdcd6";
      for (const alongX of [true, false]) {
        const offset = i * gridStep;
        const a = alongX
          ? [gridCenter[0] - gridHalf, groundY, gridCenter[1] + offset]
          : [gridCenter[0] + offset, groundY, gridCenter[1] - gridHalf];
        const b = alongX
          ? [gridCenter[0] + gridHalf, groundY, gridCenter[1] + offset]
          : [gridCenter[0] + offset, groundY, gridCenter[1] + gridHalf];
        strokeWorldSegment(ctx, projector, a, b);
      }
    }
  }

  // Orientation gizmo in the lower-left corner: the world axes X (red), Y (green), Z (blue)
  // rotated like the scene, without perspective (muted colours, distinct from the clips').
  function drawAxesGizmo(ctx, height) {
    const origin = [36, height - 36];
    const length = 24;
    const axes = [
      ["X", "#b03a2e", [1, 0, 0]],
      ["Y", "#3d8b37", [0, 1, 0]],
      ["Z", "#2e5fa3", [0, 0, 1]],
    ];
    const zero = toCamera(camera.target);
    ctx.lineWidth = 2;
    ctx.font = "11px system-ui, sans-serif";
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    for (const [label, color, d] of axes) {
      const tip = toCamera([camera.target[0] + d[0], camera.target[1] + d[1], camera.target[2] + d[2]]);
      const dx = length * (tip[0] - zero[0]);
      const dy = -length * (tip[1] - zero[1]);
      ctx.strokeStyle = color;
      ctx.fillStyle = color;
      ctx.beginPath();
      ctx.moveTo(origin[0], origin[1]);
      ctx.lineTo(origin[0] + dx, origin[1] + dy);
      ctx.stroke();
      ctx.fillText(label, origin[0] + 1.35 * dx, origin[1] + 1.35 * dy);
    }
    ctx.textAlign = "start";
    ctx.textBaseline = "alphabetic";
  }

  function strokeWorldSegment(ctx, projector, a, b) {
    const seg = clipSegment(toCamera(a), toCamera(b));
    if (!seg) return false;
    const p = projector.project(seg[0]);
    const q = projector.project(seg[1]);
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
    ctx.stroke();
    return true;
  }

  // Shadows, trails, then all bones and joints of all visible clips sorted far to near.
  function drawMovements(ctx, projector) {
    const segments = [];
    const joints = [];
    const trailJoint = (frame) => (isArm ? frame.length - 1 : 0);

    for (const clip of visibleClips()) {
      const frames = clipFrames(clip);
      const k = frameIndex(clip, state.time);
      const frame = frames[k];
      if (!Array.isArray(frame)) continue;

      // Shadows: bones flattened onto the ground.
      ctx.strokeStyle = "rgba(0, 0, 0, 0.08)";
      ctx.lineWidth = isArm ? 5 : 3;
      for (const [i, j] of bones) {
        if (isPoint3(frame[i]) && isPoint3(frame[j])) {
          strokeWorldSegment(ctx, projector, [frame[i][0], groundY, frame[i][2]], [frame[j][0], groundY, frame[j][2]]);
        }
      }

      // Trail of the root (skeleton) or end effector (arm) up to the current frame.
      ctx.strokeStyle = clip.color;
      ctx.globalAlpha = 0.35;
      ctx.lineWidth = 1.5;
      for (let f = 1; f <= k; f++) {
        const a = frames[f - 1] && frames[f - 1][trailJoint(frames[f - 1])];
        const b = frames[f] && frames[f][trailJoint(frames[f])];
        if (isPoint3(a) && isPoint3(b)) strokeWorldSegment(ctx, projector, a, b);
      }
      ctx.globalAlpha = 1;

      for (const [i, j] of bones) {
        if (!isPoint3(frame[i]) || !isPoint3(frame[j])) continue;
        const seg = clipSegment(toCamera(frame[i]), toCamera(frame[j]));
        if (!seg) continue;
        segments.push({ depth: 0.5 * (seg[0][2] + seg[1][2]), seg, clip });
      }
      frame.forEach((p, j) => {
        if (!isPoint3(p)) return;
        const c = toCamera(p);
        if (c[2] < NEAR * camera.distance) return;
        joints.push({ depth: c[2], c, clip, base: isArm && j === 0 });
      });
    }

    const items = segments.map((s) => ({ depth: s.depth, draw: () => drawBone(ctx, projector, s) }));
    for (const joint of joints) {
      items.push({ depth: joint.depth - 1e-6, draw: () => drawJoint(ctx, projector, joint) });
    }
    items.sort((a, b) => b.depth - a.depth);
    items.forEach((item) => item.draw());
    return segments.length;
  }

  // Obstacles as shaded discs (their projected radius, at least 3 px) and paths as
  // polylines; returns the number of obstacles drawn.
  function drawObstacles(ctx, projector) {
    ctx.strokeStyle = "#7a3fb0";
    ctx.lineWidth = 2;
    ctx.setLineDash([4, 3]);
    for (const path of paths) {
      const pts = Array.isArray(path) && Array.isArray(path[1]) ? path[1] : [];
      for (let i = 1; i < pts.length; i++) {
        if (isPoint3(pts[i - 1]) && isPoint3(pts[i])) strokeWorldSegment(ctx, projector, pts[i - 1], pts[i]);
      }
    }
    ctx.setLineDash([]);
    let drawn = 0;
    for (const o of obstacles) {
      if (!Array.isArray(o) || !isPoint3(o[0]) || !Number.isFinite(o[1])) continue;
      const c = toCamera(o[0]);
      if (c[2] < NEAR * camera.distance) continue;
      const p = projector.project(c);
      const r = Math.max(3, (projector.focal * o[1]) / c[2]);
      ctx.fillStyle = "rgba(200, 60, 60, 0.35)";
      ctx.strokeStyle = "rgba(160, 30, 30, 0.9)";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.arc(p[0], p[1], r, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
      drawn++;
    }
    return drawn;
  }

  function drawBone(ctx, projector, { seg, clip }) {
    const p = projector.project(seg[0]);
    const q = projector.project(seg[1]);
    ctx.strokeStyle = clip.color;
    ctx.lineCap = "round";
    ctx.lineWidth = isArm ? 6 : 3;
    ctx.setLineDash(clip.dashed ? [6, 4] : []);
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
    ctx.stroke();
    ctx.setLineDash([]);
  }

  function drawJoint(ctx, projector, { c, clip, base }) {
    const p = projector.project(c);
    const worldRadius = (isArm ? 0.025 : 0.012) * Math.max(1, extent);
    const r = Math.min(isArm ? 9 : 5, Math.max(1.5, (projector.focal * worldRadius) / c[2]));
    ctx.fillStyle = "#ffffff";
    ctx.strokeStyle = clip.color;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    if (base) {
      ctx.rect(p[0] - 1.6 * r, p[1] - 1.6 * r, 3.2 * r, 3.2 * r);
    } else {
      ctx.arc(p[0], p[1], r, 0, 2 * Math.PI);
    }
    ctx.fill();
    ctx.stroke();
  }

  function draw3d() {
    const { width, height } = fitCanvas(canvas3d, ctx3d);
    const ctx = ctx3d;
    ctx.clearRect(0, 0, width, height);
    const projector = makeProjector(width, height);
    drawGrid(ctx, projector);
    const drawn = drawMovements(ctx, projector);
    document.body.dataset.obstaclesDrawn = String(drawObstacles(ctx, projector));
    drawAxesGizmo(ctx, height);
    if (clips.length === 0) {
      ctx.fillStyle = "#6b6b6b";
      ctx.font = "14px system-ui, sans-serif";
      ctx.textAlign = "center";
      ctx.fillText("no movements in this scene", width / 2, height / 2);
      ctx.textAlign = "start";
    }
    return drawn;
  }

  // ---------------------------------------------------------------------------------------
  // Latent plot: points coloured by sequence (consecutive points joined), trajectories as
  // polylines with a start marker, and a ring on each visible linked clip's current point.

  const latentSequences = new Map(); // sequence index -> array of point indices, in order
  let latentView = null;

  if (latent) {
    const seq = Array.isArray(latent.sequence) ? latent.sequence : [];
    latent.points.forEach((p, i) => {
      const s = Number.isInteger(seq[i]) ? seq[i] : 0;
      if (!latentSequences.has(s)) latentSequences.set(s, []);
      latentSequences.get(s).push(i);
    });
    latent.trajectories = Array.isArray(latent.trajectories) ? latent.trajectories : [];

    const lo = [Infinity, Infinity];
    const hi = [-Infinity, -Infinity];
    const include = (p) => {
      if (!isPoint2(p)) return;
      for (let a = 0; a < 2; a++) {
        lo[a] = Math.min(lo[a], p[a]);
        hi[a] = Math.max(hi[a], p[a]);
      }
    };
    latent.points.forEach(include);
    latent.trajectories.forEach((t) => Array.isArray(t[1]) && t[1].forEach(include));
    if (Number.isFinite(lo[0])) {
      const span = Math.max(hi[0] - lo[0], hi[1] - lo[1], 1e-9);
      latentView = { center: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])], span };
    }
  }

  function latentTrackPoints(track) {
    if (!latent || !track) return [];
    if (track.kind === "sequence") {
      return (latentSequences.get(track.index) || []).map((i) => latent.points[i]);
    }
    const trajectory = latent.trajectories[track.index];
    return trajectory && Array.isArray(trajectory[1]) ? trajectory[1] : [];
  }

  function drawLatent() {
    if (!latent) return 0;
    const { width, height } = fitCanvas(canvasLatent, ctxLatent);
    const ctx = ctxLatent;
    ctx.clearRect(0, 0, width, height);
    if (!latentView) return 0;

    // Equal scale on both axes, 8 % margin.
    const margin = 12;
    const scale = (Math.min(width, height) - 2 * margin) / (1.08 * latentView.span);
    const toScreen = (p) => [
      width / 2 + scale * (p[0] - latentView.center[0]),
      height / 2 - scale * (p[1] - latentView.center[1]),
    ];

    // Axes through the origin when it is in view.
    ctx.strokeStyle = "#e2e2dc";
    ctx.lineWidth = 1;
    const origin = toScreen([0, 0]);
    if (origin[0] > 0 && origin[0] < width) {
      ctx.beginPath();
      ctx.moveTo(origin[0], 0);
      ctx.lineTo(origin[0], height);
      ctx.stroke();
    }
    if (origin[1] > 0 && origin[1] < height) {
      ctx.beginPath();
      ctx.moveTo(0, origin[1]);
      ctx.lineTo(width, origin[1]);
      ctx.stroke();
    }

    let drawnPoints = 0;
    for (const [s, indices] of latentSequences) {
      const color = sequenceColor(s);
      ctx.strokeStyle = color;
      ctx.globalAlpha = 0.35;
      ctx.lineWidth = 1;
      strokePolyline(ctx, indices.map((i) => latent.points[i]), toScreen);
      ctx.globalAlpha = 0.85;
      ctx.fillStyle = color;
      for (const i of indices) {
        const p = latent.points[i];
        if (!isPoint2(p)) continue;
        const q = toScreen(p);
        ctx.beginPath();
        ctx.arc(q[0], q[1], 2.5, 0, 2 * Math.PI);
        ctx.fill();
        drawnPoints++;
      }
      ctx.globalAlpha = 1;
    }

    latent.trajectories.forEach((trajectory, k) => {
      const points = Array.isArray(trajectory[1]) ? trajectory[1] : [];
      ctx.strokeStyle = trajectoryColor(k);
      ctx.lineWidth = 2;
      strokePolyline(ctx, points, toScreen);
      const start = points.find(isPoint2);
      if (start) {
        const q = toScreen(start);
        ctx.fillStyle = trajectoryColor(k);
        ctx.fillRect(q[0] - 3, q[1] - 3, 6, 6);
      }
    });

    // Current latent point of each visible linked clip.
    let highlighted = 0;
    for (const clip of visibleClips()) {
      const points = latentTrackPoints(clip.latent_track);
      if (points.length === 0) continue;
      const p = points[Math.round(framePhase(clip, state.time) * (points.length - 1))];
      if (!isPoint2(p)) continue;
      const q = toScreen(p);
      ctx.lineWidth = 2.5;
      ctx.strokeStyle = "#111111";
      ctx.beginPath();
      ctx.arc(q[0], q[1], 7, 0, 2 * Math.PI);
      ctx.stroke();
      ctx.fillStyle = clip.color;
      ctx.beginPath();
      ctx.arc(q[0], q[1], 4.5, 0, 2 * Math.PI);
      ctx.fill();
      highlighted++;
    }
    document.body.dataset.latentHighlights = String(highlighted);
    return drawnPoints;
  }

  // Strokes a polyline, breaking it at missing points.
  function strokePolyline(ctx, points, toScreen) {
    ctx.beginPath();
    let pen = false;
    for (const p of points) {
      if (!isPoint2(p)) {
        pen = false;
        continue;
      }
      const q = toScreen(p);
      if (pen) ctx.lineTo(q[0], q[1]);
      else ctx.moveTo(q[0], q[1]);
      pen = true;
    }
    ctx.stroke();
  }

  function buildLatentLegend() {
    const legend = document.getElementById("latent-legend");
    const labels = Array.isArray(latent.labels) ? latent.labels : [];
    const entries = [];
    for (const s of latentSequences.keys()) {
      entries.push([sequenceColor(s), labels[s] !== undefined ? String(labels[s]) : "sequence " + s]);
    }
    latent.trajectories.forEach((t, k) => entries.push([trajectoryColor(k), String(t[0])]));
    for (const [color, text] of entries) {
      const entry = document.createElement("span");
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = color;
      entry.append(swatch, document.createTextNode(text));
      legend.appendChild(entry);
    }
  }

  // ---------------------------------------------------------------------------------------
  // Learning curve: cost and task error of the search mean against the rollouts done, each
  // on its own axis (cost left, task error right), logarithmic when all values are positive
  // and span more than a factor of 10.

  const curve = scene.curve && Array.isArray(scene.curve.points) ? scene.curve : null;
  const canvasCurve = document.getElementById("curve");
  const ctxCurve = canvasCurve.getContext("2d");
  const curvePoints = curve
    ? curve.points.filter((p) => p !== null && typeof p === "object" && Number.isFinite(p.rollouts))
    : [];
  const CURVE_SERIES = [
    { name: "cost", value: (p) => p.cost, color: "#d62728", side: "left" },
    { name: "task error", value: (p) => p.task_error, color: "#1f77b4", side: "right" },
  ];

  function curveValues(series) {
    return curvePoints.map((p) => {
      const v = series.value(p);
      return typeof v === "number" && Number.isFinite(v) ? v : NaN;
    });
  }

  // Maps a series' values to [0, 1] (see the comment above); null without finite values.
  function seriesScale(values) {
    const finite = values.filter(Number.isFinite);
    if (finite.length === 0) return null;
    const lo = Math.min(...finite);
    const hi = Math.max(...finite);
    const log = lo > 0 && hi / lo > 10;
    const f = log ? Math.log10 : (v) => v;
    const a = f(lo);
    const span = f(hi) - a;
    return { lo, hi, log, at: (v) => (span > 0 ? (f(v) - a) / span : 0.5) };
  }

  function formatValue(v) {
    const a = Math.abs(v);
    return a !== 0 && (a < 1e-2 || a >= 1e4) ? v.toExponential(2) : v.toPrecision(3);
  }

  // Draws the curve; returns the number of finite points of each series.
  function drawCurve() {
    if (!curve) return [0, 0];
    const { width, height } = fitCanvas(canvasCurve, ctxCurve);
    const ctx = ctxCurve;
    ctx.clearRect(0, 0, width, height);
    const left = 50;
    const right = 50;
    const top = 10;
    const bottom = 26;
    const plotW = Math.max(1, width - left - right);
    const plotH = Math.max(1, height - top - bottom);
    const xMax = Math.max(1, ...curvePoints.map((p) => p.rollouts));
    const toX = (r) => left + (plotW * r) / xMax;
    ctx.strokeStyle = "#d9d9d4";
    ctx.lineWidth = 1;
    ctx.strokeRect(left, top, plotW, plotH);
    ctx.font = "10px system-ui, sans-serif";
    ctx.fillStyle = "#6b6b6b";
    ctx.textAlign = "center";
    ctx.fillText("0", left, top + plotH + 12);
    ctx.fillText(String(xMax), left + plotW, top + plotH + 12);
    ctx.fillText("rollouts", left + plotW / 2, top + plotH + 22);
    const counts = [];
    for (const series of CURVE_SERIES) {
      const values = curveValues(series);
      const scale = seriesScale(values);
      let drawn = 0;
      if (scale) {
        const toY = (v) => top + plotH * (1 - scale.at(v));
        ctx.strokeStyle = series.color;
        ctx.fillStyle = series.color;
        ctx.lineWidth = 2;
        ctx.beginPath();
        let pen = false;
        curvePoints.forEach((p, i) => {
          if (!Number.isFinite(values[i])) {
            pen = false;
            return;
          }
          const x = toX(p.rollouts);
          const y = toY(values[i]);
          if (pen) ctx.lineTo(x, y);
          else ctx.moveTo(x, y);
          pen = true;
        });
        ctx.stroke();
        curvePoints.forEach((p, i) => {
          if (!Number.isFinite(values[i])) return;
          ctx.fillRect(toX(p.rollouts) - 2, toY(values[i]) - 2, 4, 4);
          drawn++;
        });
        ctx.textAlign = series.side === "left" ? "right" : "left";
        const x = series.side === "left" ? left - 4 : left + plotW + 4;
        ctx.fillText(formatValue(scale.hi), x, top + 8);
        ctx.fillText(formatValue(scale.lo), x, top + plotH);
      }
      counts.push(drawn);
    }
    ctx.textAlign = "start";
    return counts;
  }

  function buildCurvePanel() {
    document.getElementById("curve-panel").hidden = false;
    if (curve.title) document.getElementById("curve-title").textContent = "Learning curve: " + String(curve.title);
    document.getElementById("curve-cost").textContent = curve.cost ? String(curve.cost) : "";
    const legend = document.getElementById("curve-legend");
    for (const series of CURVE_SERIES) {
      const values = curveValues(series);
      const scale = seriesScale(values);
      if (!scale) continue;
      const finite = values.filter(Number.isFinite);
      const entry = document.createElement("span");
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = series.color;
      const text =
        series.name + (series.side === "left" ? " (left" : " (right") + (scale.log ? ", log)" : ")") + ": " +
        formatValue(finite[0]) + " → " + formatValue(finite[finite.length - 1]);
      entry.append(swatch, document.createTextNode(text));
      legend.appendChild(entry);
    }
  }

  // ---------------------------------------------------------------------------------------
  // Controls: clip selector, λ slider, play/pause, scrubber.

  const checkboxes = new Map(); // clip index -> checkbox
  const rows = new Map(); // clip index -> row of the clip list
  const lambdaClips = clips
    .filter((c) => c.groupKey === "generated" && Number.isFinite(c.lambda))
    .sort((a, b) => a.lambda - b.lambda);

  function setVisible(clip, on) {
    if (on) state.visible.add(clip.index);
    else state.visible.delete(clip.index);
    const box = checkboxes.get(clip.index);
    if (box) box.checked = on;
    const row = rows.get(clip.index);
    if (row) row.dataset.visible = String(on);
    state.dirty = true;
  }

  function buildClipList() {
    const list = document.getElementById("clip-list");
    for (const group of GROUPS) {
      const members = clips.filter((c) => c.groupKey === group);
      if (members.length === 0) continue;
      const heading = document.createElement("h3");
      heading.textContent = group;
      const buttons = document.createElement("span");
      buttons.className = "group-buttons";
      for (const [label, on] of [["all", true], ["none", false]]) {
        const button = document.createElement("button");
        button.type = "button";
        button.textContent = label;
        button.addEventListener("click", () => members.forEach((c) => setVisible(c, on)));
        buttons.appendChild(button);
      }
      heading.appendChild(buttons);
      list.appendChild(heading);

      for (const clip of members) {
        const row = document.createElement("label");
        row.className = "clip-row";
        row.dataset.color = clip.color;
        row.dataset.visible = String(state.visible.has(clip.index));
        rows.set(clip.index, row);
        const box = document.createElement("input");
        box.type = "checkbox";
        box.checked = state.visible.has(clip.index);
        box.addEventListener("change", () => setVisible(clip, box.checked));
        checkboxes.set(clip.index, box);
        const swatch = document.createElement("span");
        swatch.className = clip.dashed ? "swatch dashed" : "swatch";
        swatch.style.background = clip.color;
        const name = document.createElement("span");
        name.textContent = String(clip.name);
        const meta = document.createElement("span");
        meta.className = "clip-meta";
        const lambdaText = Number.isFinite(clip.lambda) ? "λ=" + clip.lambda.toFixed(2) + " · " : "";
        meta.textContent = lambdaText + clipFrames(clip).length + " fr";
        row.append(box, swatch, name, meta);
        list.appendChild(row);
      }
    }
  }

  // Shows the generated clip whose λ is nearest `value` and hides the other λ clips.
  function selectLambda(value) {
    if (lambdaClips.length === 0) return;
    let best = lambdaClips[0];
    for (const clip of lambdaClips) {
      if (Math.abs(clip.lambda - value) < Math.abs(best.lambda - value)) best = clip;
    }
    lambdaClips.forEach((c) => setVisible(c, c === best));
    document.getElementById("lambda-value").textContent =
      "λ = " + Number(value).toFixed(3) + " → " + best.name + " (λ = " + best.lambda.toFixed(3) + ")";
  }

  function setupLambda() {
    if (lambdaClips.length === 0) return;
    const slider = document.getElementById("lambda");
    const lo = lambdaClips[0].lambda;
    const hi = lambdaClips[lambdaClips.length - 1].lambda;
    slider.min = String(lo);
    slider.max = String(hi > lo ? hi : lo + 1);
    slider.step = "any";
    const middle = lambdaClips[Math.floor((lambdaClips.length - 1) / 2)];
    slider.value = String(middle.lambda);
    slider.addEventListener("input", () => selectLambda(Number(slider.value)));
    document.getElementById("lambda-panel").hidden = false;
    if (featuredClips.length === 0) selectLambda(middle.lambda);
    else document.getElementById("lambda-value").textContent = "move the slider to show a clip with λ";
  }

  // Initially visible: the featured clips (an improved movement and its base) if any;
  // otherwise every clip without λ when there are at most 6 of them, else the first of each
  // group, and the λ slider then shows one of the clips with λ.
  const featuredClips = clips.filter((c) => c.featured === true);

  function initialVisibility() {
    if (featuredClips.length > 0) {
      featuredClips.forEach((c) => state.visible.add(c.index));
      return;
    }
    const plain = clips.filter((c) => !lambdaClips.includes(c));
    if (plain.length <= 6) {
      plain.forEach((c) => state.visible.add(c.index));
      return;
    }
    for (const group of GROUPS) {
      const first = plain.find((c) => c.groupKey === group);
      if (first) state.visible.add(first.index);
    }
  }

  const playButton = document.getElementById("play");
  const scrubber = document.getElementById("scrubber");
  const timeLabel = document.getElementById("time-label");

  function setPlaying(on) {
    state.playing = on;
    state.lastTick = null;
    playButton.textContent = on ? "Pause" : "Play";
  }

  playButton.addEventListener("click", () => setPlaying(!state.playing));
  scrubber.addEventListener("input", () => {
    setPlaying(false);
    state.time = (Number(scrubber.value) / 1000) * totalDuration();
    state.dirty = true;
  });
  document.addEventListener("keydown", (event) => {
    if (event.code === "Space" && event.target.tagName !== "INPUT" && event.target.tagName !== "BUTTON") {
      event.preventDefault();
      setPlaying(!state.playing);
    }
  });

  function updateTimeLabel() {
    const duration = totalDuration();
    scrubber.value = String(duration > 0 ? Math.round((1000 * state.time) / duration) : 0);
    const focus = visibleClips()[0];
    const frameText = focus
      ? " · frame " + (frameIndex(focus, state.time) + 1) + "/" + clipFrames(focus).length + " (" + focus.name + ")"
      : "";
    timeLabel.textContent = "t = " + state.time.toFixed(2) + " / " + duration.toFixed(2) + " s" + frameText;
  }

  // ---------------------------------------------------------------------------------------
  // Mouse: drag to orbit, wheel to zoom, double-click to reset.

  let drag = null;
  canvas3d.addEventListener("pointerdown", (event) => {
    drag = { x: event.clientX, y: event.clientY };
    canvas3d.setPointerCapture(event.pointerId);
    canvas3d.classList.add("dragging");
  });
  canvas3d.addEventListener("pointermove", (event) => {
    if (!drag) return;
    camera.yaw -= 0.01 * (event.clientX - drag.x);
    camera.pitch = Math.max(-1.45, Math.min(1.45, camera.pitch + 0.01 * (event.clientY - drag.y)));
    drag = { x: event.clientX, y: event.clientY };
    state.dirty = true;
  });
  const endDrag = () => {
    drag = null;
    canvas3d.classList.remove("dragging");
  };
  canvas3d.addEventListener("pointerup", endDrag);
  canvas3d.addEventListener("pointercancel", endDrag);
  canvas3d.addEventListener(
    "wheel",
    (event) => {
      event.preventDefault();
      const factor = Math.exp(0.0015 * event.deltaY);
      camera.distance = Math.max(0.05 * extent, Math.min(50 * extent, camera.distance * factor));
      state.dirty = true;
    },
    { passive: false }
  );
  canvas3d.addEventListener("dblclick", () => {
    camera = defaultCamera();
    state.dirty = true;
  });
  window.addEventListener("resize", () => {
    state.dirty = true;
  });

  // ---------------------------------------------------------------------------------------
  // Initial state from the URL fragment, e.g. `page.html#t=0.6&play=0&clips=0,1&lambda=0.25&yaw=0.6&pitch=0.3`:
  // t is the time in seconds, play=0 starts paused, clips lists the visible clip indices,
  // lambda moves the λ slider, yaw and pitch (radians) orient the camera.

  function applyFragment() {
    const params = new URLSearchParams(window.location.hash.replace(/^#/, ""));
    const number = (key) => (params.has(key) ? Number(params.get(key)) : NaN);
    if (params.has("clips")) {
      const wanted = new Set(params.get("clips").split(",").filter((s) => s !== "").map(Number));
      clips.forEach((c) => setVisible(c, wanted.has(c.index)));
    }
    if (Number.isFinite(number("lambda")) && lambdaClips.length > 0) {
      document.getElementById("lambda").value = String(number("lambda"));
      selectLambda(number("lambda"));
    }
    if (Number.isFinite(number("t"))) state.time = Math.max(0, Math.min(totalDuration(), number("t")));
    if (params.get("play") === "0") setPlaying(false);
    if (Number.isFinite(number("yaw"))) camera.yaw = number("yaw");
    if (Number.isFinite(number("pitch"))) camera.pitch = Math.max(-1.45, Math.min(1.45, number("pitch")));
  }

  // ---------------------------------------------------------------------------------------
  // Main loop.

  function render() {
    const bonesDrawn = draw3d();
    const pointsDrawn = drawLatent();
    const [curveCosts, curveErrors] = drawCurve();
    updateTimeLabel();
    document.body.dataset.curvePoints = String(curveCosts);
    document.body.dataset.curveErrors = String(curveErrors);
    document.body.dataset.bonesDrawn = String(bonesDrawn);
    document.body.dataset.latentPoints = String(pointsDrawn);
    document.body.dataset.clipsVisible = String(state.visible.size);
    document.body.dataset.time = state.time.toFixed(3);
    state.dirty = false;
  }

  function tick(now) {
    if (failed) return;
    try {
      if (state.playing) {
        if (state.lastTick !== null) {
          const duration = totalDuration();
          state.time += (now - state.lastTick) / 1000;
          if (state.time > duration) state.time = duration > 0 ? state.time % duration : 0;
          state.dirty = true;
        }
        state.lastTick = now;
      }
      if (state.dirty) render();
    } catch (error) {
      reportError(error.message);
      return;
    }
    window.requestAnimationFrame(tick);
  }

  try {
    initialVisibility();
    buildClipList();
    setupLambda();
    if (latent) {
      document.getElementById("latent-panel").hidden = false;
      buildLatentLegend();
    }
    if (curve) buildCurvePanel();
    applyFragment();
    render();
    if (!failed) setStatus("ok", clips.length + " clips · " + bones.length + " bones");
    window.requestAnimationFrame(tick);
  } catch (error) {
    reportError(error.message);
  }
})();
