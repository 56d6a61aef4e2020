// The mfprc replay player: decodes the segments embedded in the page (crates/replay/src/lib.rs
// documents the encoding) and plays them with three.js. Opens from file:// with no server.
// URL hash options: #segment=K&t=SECONDS&play=0&speed=X&color=u (used by the browser tests
// for screenshots at a chosen moment).
(async function () {
  'use strict';
  const app = document.getElementById('app');
  const fail = (message) => {
    const e = document.createElement('div');
    e.id = 'error';
    e.textContent = 'replay: ' + message;
    app.prepend(e);
    document.body.dataset.error = message;
  };
  window.addEventListener('error', (e) => fail(String(e.message || e)));

  const meta = JSON.parse(document.getElementById('replay-meta').textContent);
  const robot = meta.robot;
  const hash = new URLSearchParams(location.hash.replace(/^#/, ''));

  // ---- decoding --------------------------------------------------------------------------
  function base64Bytes(text) {
    const bin = atob(text.trim());
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  async function inflate(bytes) {
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
    return new Int32Array(await new Response(stream).arrayBuffer());
  }
  async function loadSegment(i) {
    const s = meta.segments[i];
    const values = await inflate(base64Bytes(document.getElementById('segment-' + i).textContent));
    if (values.length !== s.frames * meta.channels) {
      throw new Error(`segment ${i}: ${values.length} values, expected ${s.frames * meta.channels}`);
    }
    const absent = meta.absent;
    // Second differences, summed twice per column; an absent value restarts the sums.
    for (let c = 0; c < meta.channels; c++) {
      let previous = 0, delta = 0;
      for (let f = 0; f < s.frames; f++) {
        const k = c * s.frames + f;
        const dd = values[k];
        if (dd === absent) { previous = 0; delta = 0; continue; }
        delta = (delta + dd) | 0;
        previous = (previous + delta) | 0;
        values[k] = previous;
      }
    }
    return { meta: s, values, frames: s.frames };
  }
  let segments;
  try {
    segments = await Promise.all(meta.segments.map((_, i) => loadSegment(i)));
  } catch (e) {
    fail(String(e));
    return;
  }
  if (segments.length === 0) {
    fail('no segments recorded');
    return;
  }
  // Any topology: the robot's nodes, bars, cables and actuators come with the page.
  const NODE = robot.nodes;
  const CH_U = 3 * NODE, CH_Y = CH_U + 2, CH_D = CH_Y + 2, CH_TOUCH = CH_D + 2, CH_FACE = CH_TOUCH + 1;
  const at = (seg, c, f) => seg.values[c * seg.frames + f];
  const node = (seg, n, f) => [0, 1, 2].map((a) => at(seg, 3 * n + a, f) * meta.position_unit);
  const signal = (seg, c, f) => {
    const v = at(seg, c, f);
    return v === meta.absent ? NaN : v * meta.signal_unit;
  };

  // ---- page ------------------------------------------------------------------------------
  app.innerHTML = `
    <div id="view"><div id="hud"></div></div>
    <div id="bar">
      <button id="play">pause</button>
      <label>speed <select id="speed">
        <option>0.25</option><option>0.5</option><option selected>1</option><option>2</option>
        <option>4</option><option>8</option><option>16</option></select></label>
      <label>segment <select id="segment"></select></label>
      <label>colour <select id="color"><option value="tension">tension</option>
        <option value="u">command u</option></select></label>
      <label><input type="checkbox" id="follow" checked> follow</label>
      <input type="range" id="time" min="0" max="1000" value="0" step="1">
      <span id="clock"></span>
    </div>
    <canvas id="plot"></canvas>`;
  const $ = (id) => document.getElementById(id);
  meta.segments.forEach((s, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    o.textContent = `${s.name} (${((s.frames * s.every) * robot.control_period).toFixed(0)} s)`;
    $('segment').append(o);
  });

  // ---- scene -----------------------------------------------------------------------------
  const view = $('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.append(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef1f5);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 300);
  camera.up.set(0, 0, 1);
  camera.position.set(2.0, -2.4, 0.9);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = true;
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 0.9));
  const sun = new THREE.DirectionalLight(0xffffff, 0.6);
  sun.position.set(3, -2, 6);
  scene.add(sun);

  const floor = new THREE.Mesh(
    new THREE.PlaneGeometry(400, 400),
    new THREE.MeshLambertMaterial({ color: 0xb9c0c9 }));
  floor.position.z = -0.002;
  scene.add(floor);
  // A floor grid of 0.5 m squares (1 m lines darker), 24 m across, that moves with the robot
  // in whole metres. Lines are cut into 0.5 m pieces: some WebGL implementations (SwiftShader)
  // drop a line whose end lies behind the camera instead of clipping it.
  function floorGrid(step, half, color) {
    const p = [];
    for (let v = -half; v <= half + 1e-9; v += step) {
      for (let w = -half; w < half - 1e-9; w += 0.5) {
        p.push(w, v, 0.002, w + 0.5, v, 0.002, v, w, 0.002, v, w + 0.5, 0.002);
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(p, 3));
    return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color }));
  }
  const grids = [floorGrid(0.5, 12, 0x97a0ab), floorGrid(1.0, 12, 0x6c7581)];
  grids.forEach((g) => scene.add(g));

  const barColors = [0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728, 0x9467bd, 0x8c564b,
    0xe377c2, 0x7f7f7f, 0xbcbd22, 0x17becf];
  const r = robot.bar_radius;
  const bars = robot.bars.map((_, b) => {
    const geometry = new THREE.CapsuleGeometry(r, Math.max(robot.bar_lengths[b] - 2 * r, 1e-3), 6, 16);
    const color = barColors[b % barColors.length];
    const m = new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({ color, roughness: 0.6 }));
    scene.add(m);
    return m;
  });
  const cablePositions = new Float32Array(robot.cables.length * 6);
  const cableColors = new Float32Array(robot.cables.length * 6);
  const cableGeometry = new THREE.BufferGeometry();
  cableGeometry.setAttribute('position', new THREE.BufferAttribute(cablePositions, 3));
  cableGeometry.setAttribute('color', new THREE.BufferAttribute(cableColors, 3));
  scene.add(new THREE.LineSegments(cableGeometry, new THREE.LineBasicMaterial({ vertexColors: true })));
  const actuatorGeometry = new THREE.CylinderGeometry(r * 0.5, r * 0.5, 1, 12);
  const actuators = robot.actuators.map(() => {
    const m = new THREE.Mesh(actuatorGeometry, new THREE.MeshStandardMaterial({ color: 0x444444 }));
    scene.add(m);
    return m;
  });
  const faceGeometry = new THREE.BufferGeometry();
  faceGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(9), 3));
  const faceMesh = new THREE.Mesh(faceGeometry, new THREE.MeshBasicMaterial({
    color: 0xff2a8a, transparent: true, opacity: 0.45, side: THREE.DoubleSide, depthWrite: false }));
  scene.add(faceMesh);
  const trailGeometry = new THREE.BufferGeometry();
  let trailPositions = new Float32Array(3);
  trailGeometry.setAttribute('position', new THREE.BufferAttribute(trailPositions, 3));
  scene.add(new THREE.Line(trailGeometry, new THREE.LineBasicMaterial({ color: 0x111111 })));

  // Blue (compressed or short) - grey - red (stretched or long), saturating at `scale`.
  function diverging(v, scale, out, k) {
    const t = Math.max(-1, Math.min(1, v / scale));
    const grey = [0.55, 0.55, 0.55];
    const end = t < 0 ? [0.12, 0.35, 0.85] : [0.85, 0.15, 0.12];
    const a = Math.abs(t);
    for (let i = 0; i < 3; i++) out[k + i] = grey[i] + a * (end[i] - grey[i]);
  }

  const Y = new THREE.Vector3(0, 1, 0);
  const tmpA = new THREE.Vector3(), tmpB = new THREE.Vector3(), tmpD = new THREE.Vector3();
  function place(mesh, a, b, scaleLength) {
    tmpA.set(a[0], a[1], a[2]);
    tmpB.set(b[0], b[1], b[2]);
    tmpD.subVectors(tmpB, tmpA);
    const length = tmpD.length();
    mesh.position.addVectors(tmpA, tmpB).multiplyScalar(0.5);
    if (length > 0) mesh.quaternion.setFromUnitVectors(Y, tmpD.clone().divideScalar(length));
    if (scaleLength) mesh.scale.set(1, length, 1);
    return length;
  }

  // ---- state -----------------------------------------------------------------------------
  let current = Math.min(Math.max(parseInt(hash.get('segment') || '0', 10) || 0, 0), segments.length - 1);
  let seconds = parseFloat(hash.get('t') || '0') || 0;
  let playing = hash.get('play') !== '0';
  let colorMode = hash.get('color') === 'u' ? 'u' : 'tension';
  if (hash.get('speed')) $('speed').value = hash.get('speed');
  $('segment').value = String(current);
  $('color').value = colorMode;
  $('play').textContent = playing ? 'pause' : 'play';
  let lastFrame = -1;
  let framesShown = 0;

  const frameSeconds = (seg) => seg.meta.every * robot.control_period;
  const cableLength = (seg, [i, j], f) => {
    const a = node(seg, i, f), b = node(seg, j, f);
    return Math.hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
  };
  // The cables' mean tension in a segment's first frame: colours are relative to it (red
  // tighter, blue slacker), since every cable is prestressed.
  const cableTension = (seg, k, f) =>
    robot.cable_stiffnesses[k] * (cableLength(seg, robot.cables[k], f) - robot.cable_rest_lengths[k]);
  const meanTension = segments.map((seg) => robot.cables.reduce(
    (sum, c, k) => sum + cableTension(seg, k, 0), 0) / robot.cables.length);
  function rebuildTrail(seg) {
    trailPositions = new Float32Array(seg.frames * 3);
    for (let f = 0; f < seg.frames; f++) {
      let c = [0, 0, 0];
      for (let n = 0; n < NODE; n++) {
        const p = node(seg, n, f);
        for (let a = 0; a < 3; a++) c[a] += p[a] / NODE;
      }
      trailPositions.set([c[0], c[1], 0.004], 3 * f);
    }
    trailGeometry.setAttribute('position', new THREE.BufferAttribute(trailPositions, 3));
  }
  rebuildTrail(segments[current]);

  function showFrame(f) {
    const seg = segments[current];
    const nodes = [];
    for (let n = 0; n < NODE; n++) nodes.push(node(seg, n, f));
    robot.bars.forEach(([i, j], b) => place(bars[b], nodes[i], nodes[j], false));
    const u = [signal(seg, CH_U, f), signal(seg, CH_U + 1, f)];
    const t0 = meanTension[current];
    robot.cables.forEach(([i, j], k) => {
      cablePositions.set(nodes[i], 6 * k);
      cablePositions.set(nodes[j], 6 * k + 3);
      const tension = cableTension(seg, k, f);
      if (colorMode === 'tension') {
        diverging(tension - t0, 0.5 * Math.max(Math.abs(t0), 1), cableColors, 6 * k);
      } else {
        cableColors.fill(0.55, 6 * k, 6 * k + 3);
      }
      cableColors.copyWithin(6 * k + 3, 6 * k, 6 * k + 3);
    });
    cableGeometry.attributes.position.needsUpdate = true;
    cableGeometry.attributes.color.needsUpdate = true;
    robot.actuators.forEach(([i, j], k) => {
      const length = place(actuators[k], nodes[i], nodes[j], true);
      const color = new Float32Array(3);
      if (colorMode === 'tension') {
        const rest = robot.actuator_lengths[k] * u[k];
        const stiffness = robot.actuator_stiffnesses[k];
        diverging(stiffness * (length - rest), stiffness * 0.05, color, 0);
      } else {
        diverging(u[k] - 1, 0.8, color, 0);
      }
      actuators[k].material.color.setRGB(color[0], color[1], color[2]);
    });
    const face = at(seg, CH_FACE, f);
    faceMesh.visible = face > 0;
    if (face > 0) {
      const corners = robot.faces[face - 1];
      const p = faceGeometry.attributes.position.array;
      corners.forEach((n, k) => p.set([nodes[n][0], nodes[n][1], nodes[n][2]], 3 * k));
      faceGeometry.attributes.position.needsUpdate = true;
      faceGeometry.computeBoundingSphere();
    }
    trailGeometry.setDrawRange(0, f + 1);
    const com = [0, 1, 2].map((a) => nodes.reduce((s, p) => s + p[a], 0) / NODE);
    grids.forEach((g) => g.position.set(Math.round(com[0]), Math.round(com[1]), 0));
    if ($('follow').checked) {
      const dx = com[0] - controls.target.x, dy = com[1] - controls.target.y;
      controls.target.set(com[0], com[1], Math.max(0.15, com[2]));
      camera.position.x += dx;
      camera.position.y += dy;
    }
    const step = seg.meta.first_step + f * seg.meta.every;
    const t = f * frameSeconds(seg);
    $('hud').innerHTML =
      `<b>${seg.meta.name}</b> &nbsp; t = ${t.toFixed(2)} s (step ${step}) &nbsp; ` +
      `bottom face ${face > 0 ? face : 'none'} &nbsp; COM (${com[0].toFixed(2)}, ${com[1].toFixed(2)}) m &nbsp; ` +
      `u = (${u[0].toFixed(3)}, ${u[1].toFixed(3)})<br>` +
      (colorMode === 'tension'
        ? `cables and actuators: red tighter, blue slacker (cables against their mean ${t0.toFixed(1)} N at the segment's start)`
        : 'actuators: red u > 1, blue u < 1');
    $('clock').textContent = `${t.toFixed(1)} / ${((seg.frames - 1) * frameSeconds(seg)).toFixed(1)} s`;
    $('time').value = String(Math.round(1000 * f / Math.max(1, seg.frames - 1)));
    drawPlot(seg, f);
    framesShown++;
    document.body.dataset.segment = String(current);
    document.body.dataset.frame = String(f);
    document.body.dataset.framesShown = String(framesShown);
  }

  // ---- y(t) against the target -----------------------------------------------------------
  const plot = $('plot');
  function drawPlot(seg, f) {
    const w = plot.clientWidth, h = plot.clientHeight;
    if (plot.width !== w) plot.width = w;
    if (plot.height !== h) plot.height = h;
    const g = plot.getContext('2d');
    g.clearRect(0, 0, w, h);
    const span = Math.round(8 / frameSeconds(seg));
    const f0 = Math.max(0, f - span), f1 = Math.min(seg.frames - 1, f + Math.round(span / 4));
    const solid = seg.meta.has_output ? CH_Y : CH_U;
    const series = [[solid, '#1f77b4', []], [solid + 1, '#ff7f0e', []]];
    if (seg.meta.has_target) series.push([CH_D, '#1f77b4', [4, 4]], [CH_D + 1, '#ff7f0e', [4, 4]]);
    let lo = Infinity, hi = -Infinity;
    for (const [c] of series) for (let k = f0; k <= f1; k++) {
      const v = signal(seg, c, k);
      if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
    if (!(hi > lo)) { lo -= 0.5; hi += 0.5; }
    const x = (k) => 40 + (w - 50) * (k - f0) / Math.max(1, f1 - f0);
    const y = (v) => h - 18 - (h - 30) * (v - lo) / (hi - lo);
    g.font = '11px sans-serif';
    g.fillStyle = '#333';
    g.fillText(hi.toFixed(2), 2, 14);
    g.fillText(lo.toFixed(2), 2, h - 18);
    g.fillText((seg.meta.has_output ? 'y1, y2 (solid)' : 'u1, u2 (solid)') +
      (seg.meta.has_target ? ', targets d1, d2 (dotted)' : ''), 44, h - 4);
    for (const [c, color, dash] of series) {
      g.strokeStyle = color;
      g.setLineDash(dash);
      g.beginPath();
      let pen = false;
      for (let k = f0; k <= f1; k++) {
        const v = signal(seg, c, k);
        if (!Number.isFinite(v)) { pen = false; continue; }
        if (pen) g.lineTo(x(k), y(v)); else g.moveTo(x(k), y(v));
        pen = true;
      }
      g.stroke();
    }
    g.setLineDash([]);
    g.strokeStyle = '#000';
    g.beginPath();
    g.moveTo(x(f), 4);
    g.lineTo(x(f), h - 16);
    g.stroke();
  }

  // ---- controls --------------------------------------------------------------------------
  $('play').onclick = () => {
    playing = !playing;
    $('play').textContent = playing ? 'pause' : 'play';
  };
  $('segment').onchange = () => {
    current = parseInt($('segment').value, 10);
    seconds = 0;
    lastFrame = -1;
    rebuildTrail(segments[current]);
  };
  $('color').onchange = () => { colorMode = $('color').value; lastFrame = -1; };
  $('time').oninput = () => {
    const seg = segments[current];
    seconds = parseInt($('time').value, 10) / 1000 * (seg.frames - 1) * frameSeconds(seg);
  };
  window.addEventListener('keydown', (e) => { if (e.code === 'Space') { $('play').click(); e.preventDefault(); } });
  function resize() {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = w + 'px';
    renderer.domElement.style.height = h + 'px';
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    lastFrame = -1;
  }
  window.addEventListener('resize', resize);
  resize();

  let lastTime = null;
  function tick(now) {
    const seg = segments[current];
    if (lastTime !== null && playing) {
      seconds += Math.min(0.25, (now - lastTime) / 1000) * parseFloat($('speed').value);
      const end = (seg.frames - 1) * frameSeconds(seg);
      if (seconds > end) seconds = 0;
    }
    lastTime = now;
    const f = Math.min(seg.frames - 1, Math.max(0, Math.floor(seconds / frameSeconds(seg))));
    if (f !== lastFrame) {
      showFrame(f);
      lastFrame = f;
    }
    controls.update();
    renderer.render(scene, camera);
    requestAnimationFrame(tick);
  }
  showFrame(Math.min(segments[current].frames - 1, Math.floor(seconds / frameSeconds(segments[current]))));
  // Start the camera beside the robot at the chosen moment.
  camera.position.set(controls.target.x + 2.0, controls.target.y - 2.4, 0.9);
  document.body.dataset.ready = '1';
  requestAnimationFrame(tick);
})();
