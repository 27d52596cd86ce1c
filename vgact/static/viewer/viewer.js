/* vgact viewer: a run in 3D (three.js), a timeline across its keyframes, each character's state.
 *
 * A classic script (no ES modules), so that the exported page also runs from file://. It reads
 * window.THREE (vendor/three.min.js: three.js + GLTFLoader, OrbitControls, CSS2DRenderer) and
 * window.VGACT_RUN (run.js, written by `vgact view`; see vgact/viewer.py for its fields).
 * vgact's world is z-up, in metres: the camera's up is +z, and a y-up animation.glb is turned
 * +90 degrees about x on loading, so every position here is in vgact's frame.
 * Tests drive the page through window.vgactViewer (see the end of this file).
 */
(function () {
  'use strict';

  const errors = [];
  window.addEventListener('error', (e) => errors.push(String(e.message || e)));
  window.addEventListener('unhandledrejection', (e) => errors.push(String((e.reason && e.reason.message) || e.reason)));

  const api = { ready: false, failed: null, errors };
  window.vgactViewer = api;

  const $ = (id) => document.getElementById(id);
  const THREE = window.THREE;
  const RUN = window.VGACT_RUN;

  function fatal(message) {
    api.failed = String(message);
    const box = $('fatal');
    box.textContent = String(message);
    box.hidden = false;
  }

  if (!THREE || !THREE.GLTFLoader) { fatal('vendor/three.min.js did not load — reinstall vgact'); return; }
  if (!RUN) { fatal(window.VGACT_RUN_ERROR || 'run.js did not load — start the page with `vgact view WORK`'); return; }

  // ------------------------------------------------------------------------------------------
  // The run's data

  const activity = RUN.activity;
  const placement = RUN.placement;
  const animation = RUN.animation;
  const PALETTE = ['#e6194b', '#3cb44b', '#4363d8', '#f58231', '#911eb4', '#42d4f4', '#f032e6',
                   '#9a6324', '#469990', '#800000', '#808000', '#000075', '#bfef45', '#dcbeff'];
  const HOLD = 1.0;   // s a figure stays at a placed keyframe (placement-only runs)
  const MOVE = 2.0;   // s it takes to the next one

  const keyframeIndices = (() => {
    const src = (activity && activity.keyframes) || (placement && placement.keyframes) || [];
    return [...new Set(src.map((k) => k.index))].sort((a, b) => a - b);
  })();

  function byIndex(list, index) {
    return (list || []).find((k) => k.index === index) || null;
  }

  function activityState(id, k) {
    const kf = activity && byIndex(activity.keyframes, k);
    return (kf && kf.states.find((s) => s.character === id)) || null;
  }

  function placementState(id, k) {
    const kf = placement && byIndex(placement.keyframes, k);
    return (kf && (kf.characters || []).find((c) => c.character === id)) || null;
  }

  // placement-only: an absent character's entrance (it walks in from there and out to it, unseen)
  function absentState(id, k) {
    const kf = placement && byIndex(placement.keyframes, k);
    const a = kf && (kf.absent || []).find((c) => c.character === id);
    return a ? { position: a.position, body_yaw: 0, head_yaw: 0, pose: 'standing', absent: true } : null;
  }

  function characterIds(glbNames) {
    if (activity && activity.characters) return activity.characters.map((c) => c.id);
    const ids = new Set();
    for (const kf of (placement && placement.keyframes) || []) for (const c of kf.characters || []) ids.add(c.character);
    for (const n of glbNames || []) ids.add(n);
    return [...ids].sort((a, b) => Number(a.split('_')[1]) - Number(b.split('_')[1]));
  }

  const roles = {};
  for (const c of (activity && activity.characters) || []) roles[c.id] = c.role;

  // animation.json's per-character timelines, read leniently: {characters: [{id|character,
  // timeline|clips: [{clip|name, start, end}]}]} or {characters: {id: {...}}}.
  function animationEntry(id) {
    if (!animation) return null;
    const chars = animation.characters || [];
    return (Array.isArray(chars) ? chars.find((c) => (c.character || c.id) === id) : chars[id]) || null;
  }

  function timelineOf(id) {
    const entry = animationEntry(id);
    if (!entry) return [];
    if (Array.isArray(entry)) return entry;
    return entry.timeline || entry.clips || [];
  }

  // What a character does at time t, from animation.json: 'watch', 'walk → keyframe 2', ...
  function clipAt(id, t) {
    const tl = timelineOf(id);
    let seg = tl.find((s) => typeof s.start === 'number' && typeof s.end === 'number' && s.start <= t + 1e-6 && t < s.end - 1e-6);
    if (!seg && tl.length && t >= tl[tl.length - 1].end - 1e-6) seg = tl[tl.length - 1];
    if (!seg) return null;
    const name = seg.clip || seg.name || seg.kind || null;
    return seg.kind === 'move' && typeof seg.keyframe === 'number' ? `${name} → keyframe ${seg.keyframe}` : name;
  }

  function colourOf(id, node) {
    const c = (node && node.userData && node.userData.colour) || (animationEntry(id) || {}).colour;
    return Array.isArray(c) && c.length >= 3 ? `rgb(${c[0]}, ${c[1]}, ${c[2]})` : null;
  }

  // Keyframe start times: animation.json's when it gives them, else spread evenly.
  function keyframeTimesFromAnimation() {
    if (!animation) return null;
    const out = {};
    const list = animation.keyframes || [];
    if (Array.isArray(list)) {
      for (const k of list) {
        const t = [k.time, k.start, k.t].find((v) => typeof v === 'number');
        if (typeof k.index === 'number' && t !== undefined) out[k.index] = t;
      }
    }
    const kt = animation.keyframe_times;
    if (Array.isArray(kt)) kt.forEach((t, i) => { if (keyframeIndices[i] !== undefined) out[keyframeIndices[i]] = t; });
    else if (kt && typeof kt === 'object') for (const [k, t] of Object.entries(kt)) out[Number(k)] = t;
    return keyframeIndices.every((k) => typeof out[k] === 'number') && keyframeIndices.length ? out : null;
  }

  // ------------------------------------------------------------------------------------------
  // three.js set-up

  const viewport = $('viewport');
  const renderer = new THREE.WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  const BACKGROUND = new THREE.Color(0xdfe3e8);
  renderer.setClearColor(BACKGROUND, 1);
  viewport.appendChild(renderer.domElement);

  const labelRenderer = new THREE.CSS2DRenderer();
  labelRenderer.domElement.className = 'labels';
  viewport.appendChild(labelRenderer.domElement);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, 1, 0.05, 500);
  camera.up.set(0, 0, 1);   // vgact is z-up; OrbitControls keeps camera.up, so set it first
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  controls.addEventListener('change', () => requestRender());

  const hemi = new THREE.HemisphereLight(0xffffff, 0x7d838c, 2.2);
  hemi.position.set(0, 0, 1);
  scene.add(hemi);
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(4, -6, 10);
  scene.add(sun);

  const world = new THREE.Group();   // the scene and the characters, in vgact's frame
  world.name = 'vgact_world';
  scene.add(world);

  const grid = new THREE.GridHelper(60, 60, 0xb4bbc6, 0xc8cdd5);
  grid.rotation.x = Math.PI / 2;     // GridHelper lies in x-z; vgact's floor is x-y
  grid.position.z = -0.002;
  scene.add(grid);

  let needsRender = true;
  function requestRender() { needsRender = true; }

  function resize() {
    const w = Math.max(1, viewport.clientWidth);
    const h = Math.max(1, viewport.clientHeight);
    renderer.setSize(w, h, true);
    labelRenderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    requestRender();
  }
  window.addEventListener('resize', resize);

  // ------------------------------------------------------------------------------------------
  // Loading

  function loadBinary(rel) {
    const inline = RUN.files && RUN.files[rel];
    if (inline) {
      const bin = atob(inline);
      const bytes = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
      return Promise.resolve(bytes.buffer);
    }
    return fetch('run/' + rel.split('/').map(encodeURIComponent).join('/')).then((r) => {
      if (!r.ok) throw new Error(`run/${rel}: HTTP ${r.status}`);
      return r.arrayBuffer();
    });
  }

  const gltfLoader = new THREE.GLTFLoader();
  function parseGLB(buffer, what) {
    return new Promise((resolve, reject) => gltfLoader.parse(buffer, '', resolve,
      (e) => reject(new Error(`${what}: ${(e && e.message) || e}`))));
  }

  function categoryColor(name) {
    let h = 0;
    for (const ch of name) h = (h * 31 + ch.charCodeAt(0)) >>> 0;
    return new THREE.Color().setHSL((h % 360) / 360, 0.35, 0.62);
  }

  function boxMesh(box, material) {
    const [sx, sy, sz] = box.size;
    const mesh = new THREE.Mesh(new THREE.BoxGeometry(sx, sy, sz), material);
    mesh.position.set(...box.center);
    mesh.rotation.z = box.yaw || 0;
    return mesh;
  }

  const STRUCTURE_MATERIAL = {
    floor: new THREE.MeshStandardMaterial({ color: 0xd9cbb2, roughness: 0.95 }),
    wall: new THREE.MeshStandardMaterial({ color: 0xf2f0eb, roughness: 0.9 }),
    window: new THREE.MeshStandardMaterial({ color: 0x9cc6e8, transparent: true, opacity: 0.35 }),
  };

  // Without animation.glb: the scene from scene.json, each object's own mesh, its dressed shape
  // (RUN.dressed: one glTF of the box-only objects' shapes, a node per object) or its box.
  async function buildSceneFromJson() {
    const group = new THREE.Group();
    group.name = 'scene';
    const jobs = [];
    if (RUN.dressed) {
      jobs.push(loadBinary(RUN.dressed).then((buf) => parseGLB(buf, RUN.dressed)).then((g) => {
        for (const node of [...g.scene.children]) group.add(node);   // z-up world frame, named per object
      }));
    }
    for (const o of RUN.scene.objects) {
      if (o.dressed) continue;
      if (o.mesh) {
        jobs.push(loadBinary(o.mesh).then((buf) => parseGLB(buf, o.mesh)).then((g) => {
          g.scene.name = o.name;   // per-object meshes are written in vgact's z-up world frame
          group.add(g.scene);
        }));
      } else {
        const m = boxMesh(o.box, new THREE.MeshStandardMaterial({ color: categoryColor(o.category), roughness: 0.8 }));
        m.name = o.name;
        group.add(m);
      }
    }
    for (const s of RUN.scene.structure) {
      if (s.kind === 'ceiling' || s.kind === 'door') continue;   // hidden: we look from above; doors are open
      const mat = STRUCTURE_MATERIAL[s.kind] || STRUCTURE_MATERIAL.wall;
      if (s.mesh) {
        jobs.push(loadBinary(s.mesh).then((buf) => parseGLB(buf, s.mesh)).then((g) => {
          g.scene.name = s.kind;
          g.scene.userData.kind = s.kind;
          group.add(g.scene);
        }));
      } else if (s.box) {
        const m = boxMesh(s.box, mat);
        m.name = s.kind;
        m.userData.kind = s.kind;
        group.add(m);
      }
    }
    await Promise.all(jobs);
    return group;
  }

  // A simple figure per character for runs without animation.glb: a body per pose, a head
  // with a nose that shows where it looks (head_yaw), in the character's colour.
  function makeFigure(id, color) {
    const root = new THREE.Group();
    root.name = id;
    const mat = new THREE.MeshStandardMaterial({ color, roughness: 0.6 });
    const skin = new THREE.MeshStandardMaterial({ color: 0xf1d3b3, roughness: 0.7 });
    const capsule = (r, len) => new THREE.Mesh(new THREE.CapsuleGeometry(r, len, 4, 12), mat);
    const poses = {};
    // standing: position = feet
    const standing = new THREE.Group();
    const sBody = capsule(0.19, 1.05); sBody.rotation.x = Math.PI / 2; sBody.position.z = 0.72; standing.add(sBody);
    poses.standing = { group: standing, head: [0, 0, 1.58] };
    // sitting: position = hip (the sitting point)
    const sitting = new THREE.Group();
    const torso = capsule(0.19, 0.4); torso.rotation.x = Math.PI / 2; torso.position.z = 0.33; sitting.add(torso);
    const thighs = capsule(0.15, 0.3); thighs.rotation.z = Math.PI / 2; thighs.position.set(0.22, 0, 0.05); sitting.add(thighs);
    const shins = capsule(0.12, 0.3); shins.rotation.x = Math.PI / 2; shins.position.set(0.45, 0, -0.2); sitting.add(shins);
    poses.sitting = { group: sitting, head: [0, 0, 0.82] };
    // lying: position = pelvis, the body along the character's facing direction
    const lying = new THREE.Group();
    const lBody = capsule(0.19, 1.0); lBody.rotation.z = Math.PI / 2; lBody.position.set(0.25, 0, 0.12); lying.add(lBody);
    poses.lying = { group: lying, head: [0.95, 0, 0.14] };
    for (const p of Object.values(poses)) { p.group.visible = false; root.add(p.group); }
    const head = new THREE.Group();
    head.name = `${id}_head`;
    head.add(new THREE.Mesh(new THREE.SphereGeometry(0.13, 16, 12), skin));
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.04, 0.1, 8), mat);
    nose.rotation.z = -Math.PI / 2; nose.position.x = 0.15; head.add(nose);
    root.add(head);
    function setPose(pose) {
      const p = poses[pose] || poses.standing;
      for (const q of Object.values(poses)) q.group.visible = q === p;
      head.position.set(...p.head);
    }
    setPose('standing');
    return { root, head, setPose };
  }

  const zAxis = new THREE.Vector3(0, 0, 1);
  function yawQuat(yaw) { return new THREE.Quaternion().setFromAxisAngle(zAxis, yaw || 0); }

  // The placement-only timeline: hold HOLD s at each keyframe, move in MOVE s to the next.
  function placementClip(figures, ids) {
    const times = [];
    keyframeIndices.forEach((k, i) => { times.push(i * (HOLD + MOVE)); });
    const tracks = [];
    for (const id of ids) {
      const ts = [], pos = [], rot = [], head = [], seen = [], shown = [];
      keyframeIndices.forEach((k, i) => {
        const p = placementState(id, k) || absentState(id, k);
        if (!p) return;
        const cameIn = !p.absent && i > 0 && absentState(id, keyframeIndices[i - 1]);
        seen.push(cameIn ? times[i - 1] + HOLD : times[i]);   // seen from the start of the walk in
        shown.push(...(p.absent ? [0, 0, 0] : [1, 1, 1]));
        for (const t of [times[i], times[i] + (i < keyframeIndices.length - 1 ? HOLD : 0)]) {
          if (ts.length && t <= ts[ts.length - 1]) continue;
          ts.push(t);
          pos.push(...p.position);
          rot.push(...yawQuat(p.body_yaw).toArray());
          head.push(...yawQuat(p.head_yaw).toArray());
        }
      });
      if (!ts.length) { figures[id].root.visible = false; continue; }
      tracks.push(new THREE.VectorKeyframeTrack(`${id}.position`, ts, pos));
      tracks.push(new THREE.QuaternionKeyframeTrack(`${id}.quaternion`, ts, rot));
      tracks.push(new THREE.QuaternionKeyframeTrack(`${id}_head.quaternion`, ts, head));
      if (shown.includes(0)) tracks.push(new THREE.VectorKeyframeTrack(`${id}.scale`, seen, shown, THREE.InterpolateDiscrete));
    }
    const duration = times.length ? times[times.length - 1] : 0;
    const kt = {};
    keyframeIndices.forEach((k, i) => { kt[k] = times[i]; });
    return { clip: new THREE.AnimationClip('placement', duration, tracks), keyframeTimes: kt };
  }

  // placement-only: is the figure between two placed keyframes, walking from one to the next?
  function walkingAt(id, t) {
    for (let i = keyframeIndices.length - 1; i >= 0; i--) {
      const t0 = keyframeTimes[keyframeIndices[i]];
      if (t + 1e-6 < t0) continue;
      const here = placementState(id, keyframeIndices[i]);
      const next = i + 1 < keyframeIndices.length ? placementState(id, keyframeIndices[i + 1]) : null;
      return Boolean(t > t0 + HOLD + 1e-6 && next && here &&
        Math.hypot(next.position[0] - here.position[0], next.position[1] - here.position[1]) > 0.05);
    }
    return false;
  }

  // placement-only: the pose of the keyframe being held, standing while walking
  function poseAtTime(id, t) {
    if (walkingAt(id, t)) return 'standing';
    const p = placementState(id, keyframeAt(t));
    return p ? p.pose : 'standing';
  }

  // ------------------------------------------------------------------------------------------
  // State

  let mixer = null;
  let actions = [];
  let duration = 0;
  let keyframeTimes = {};
  let time = 0;
  let playing = false;
  let currentKeyframe = keyframeIndices.length ? keyframeIndices[0] : null;
  let selected = null;
  const characters = [];   // {id, role, color, root, label, figure?}
  const byId = {};

  const ring = new THREE.Mesh(new THREE.RingGeometry(0.32, 0.42, 40),
    new THREE.MeshBasicMaterial({ color: 0x2563eb, transparent: true, opacity: 0.9 }));
  ring.visible = false;
  ring.renderOrder = 10;
  scene.add(ring);

  function findCharacterNode(root, id) {
    let hit = null;
    root.traverse((n) => {
      if (hit) return;
      if (n.name === id || (n.userData && (n.userData.character === id || (n.userData.vgact && n.userData.vgact.character === id)))) hit = n;
    });
    return hit;
  }

  // The first clearly coloured material of a character (its label takes that colour).
  function meshColor(root) {
    let out = null;
    root.traverse((m) => {
      if (out || !m.isMesh) return;
      const mat = Array.isArray(m.material) ? m.material[0] : m.material;
      if (!mat || !mat.color) return;
      const hsl = mat.color.getHSL({});
      if (hsl.s > 0.25 && hsl.l > 0.15 && hsl.l < 0.85) out = '#' + mat.color.getHexString(THREE.SRGBColorSpace);
    });
    return out;
  }

  function glbCharacterNames(root) {
    const names = [];
    root.traverse((n) => { if (/^character_\d+$/.test(n.name)) names.push(n.name); });
    return names;
  }

  function makeLabel(c) {
    const div = document.createElement('div');
    div.className = 'char-label';
    div.dataset.character = c.id;
    div.style.setProperty('--c', c.color);
    const b = document.createElement('b');
    b.textContent = c.id;
    div.appendChild(b);
    if (c.role) {
      const r = document.createElement('span');
      r.className = 'role';
      r.textContent = ' · ' + c.role;
      div.appendChild(r);
    }
    div.addEventListener('pointerdown', (e) => e.stopPropagation());
    div.addEventListener('click', (e) => { e.stopPropagation(); select(c.id); });
    const holder = document.createElement('div');   // CSS2DRenderer owns its transform; the label's own shifts it
    holder.appendChild(div);
    const obj = new THREE.CSS2DObject(holder);
    obj.center.set(0.5, 1);
    scene.add(obj);
    return obj;
  }

  const tmpBox = new THREE.Box3();
  const tmpV = new THREE.Vector3();
  function updateLabels() {
    world.updateMatrixWorld(true);
    for (const c of characters) {
      const visible = c.root.visible && c.root.scale.x > 1e-3;   // (scaled to 0: absent, not in the scene)
      c.label.visible = visible;
      if (!visible) continue;
      tmpBox.setFromObject(c.root);
      if (tmpBox.isEmpty()) c.root.getWorldPosition(tmpV).add(new THREE.Vector3(0, 0, 1.8));
      else tmpBox.getCenter(tmpV).setZ(tmpBox.max.z + 0.12);
      c.label.position.copy(tmpV);
    }
    if (selected && byId[selected]) {
      const c = byId[selected];
      c.root.getWorldPosition(tmpV);
      ring.position.set(tmpV.x, tmpV.y, 0.015);
      ring.visible = c.root.visible;
    } else {
      ring.visible = false;
    }
  }

  function keyframeAt(t) {
    let k = keyframeIndices.length ? keyframeIndices[0] : null;
    for (const idx of keyframeIndices) if (keyframeTimes[idx] <= t + 1e-6) k = idx;
    return k;
  }

  function seek(t) {
    time = Math.min(Math.max(0, t), duration);
    if (mixer) {
      for (const a of actions) {
        a.enabled = true;
        a.paused = false;
        a.time = Math.min(time, a.getClip().duration);
      }
      mixer.update(0);
    }
    for (const c of characters) if (c.figure) c.figure.setPose(poseAtTime(c.id, time));
    const k = keyframeAt(time);
    const changed = k !== currentKeyframe;
    currentKeyframe = k;
    updateLabels();
    updateTimelineUI();
    if (changed) { updatePlan(); }
    if (selected) showInfo(selected);
    requestRender();
  }

  // ------------------------------------------------------------------------------------------
  // UI

  const slider = $('slider');
  const playBtn = $('play');

  function fmt(t) { return `${t.toFixed(1)} s`; }

  function updateTimelineUI() {
    slider.value = String(time);
    $('clock').textContent = fmt(time);
    const n = keyframeIndices.length;
    const pos = keyframeIndices.indexOf(currentKeyframe);
    $('keyframe-label').textContent = n ? `keyframe ${currentKeyframe} (${pos + 1}/${n})` : 'no keyframes';
    for (const b of $('ticks').children) b.classList.toggle('current', Number(b.dataset.keyframe) === currentKeyframe);
    playBtn.textContent = playing ? '❚❚' : '▶';
    playBtn.setAttribute('aria-label', playing ? 'Pause' : 'Play');
  }

  function buildTicks() {
    const ticks = $('ticks');
    ticks.textContent = '';
    for (const k of keyframeIndices) {
      const b = document.createElement('button');
      b.type = 'button';
      b.dataset.keyframe = String(k);
      b.textContent = String(k);
      b.title = `keyframe ${k} at ${fmt(keyframeTimes[k] || 0)}`;
      b.style.left = duration > 0 ? `${(100 * (keyframeTimes[k] || 0)) / duration}%` : '0%';
      b.addEventListener('click', () => { setPlaying(false); seek(keyframeTimes[k] || 0); });
      ticks.appendChild(b);
    }
  }

  function setPlaying(on) {
    playing = Boolean(on) && duration > 0;
    if (playing && time >= duration - 1e-6) seek(0);
    lastFrame = performance.now();
    updateTimelineUI();
  }

  playBtn.addEventListener('click', () => setPlaying(!playing));
  slider.addEventListener('input', () => { const t = Number(slider.value); setPlaying(false); seek(t); });
  window.addEventListener('keydown', (e) => {
    if (e.key === ' ' && e.target.tagName !== 'BUTTON') { e.preventDefault(); setPlaying(!playing); }
    if (e.key === 'Escape') { $('lightbox').hidden = true; select(null); }
  });

  function dlRow(dl, term, value) {
    if (value === undefined || value === null || value === '') return;
    const dt = document.createElement('dt');
    dt.textContent = term;
    const dd = document.createElement('dd');
    dd.textContent = String(value);
    dl.append(dt, dd);
  }

  function targetText(target) {
    if (!target) return '';
    return roles[target] ? `${target} (${roles[target]})` : target;
  }

  const deg = (r) => `${Math.round((r * 180) / Math.PI)}°`;

  function showInfo(id) {
    const c = byId[id];
    const body = $('info-body');
    body.textContent = '';
    const h = document.createElement('h2');
    const sw = document.createElement('span');
    sw.className = 'swatch';
    sw.style.background = c.color;
    h.append(sw, document.createTextNode(c.role ? `${c.id} — ${c.role}` : c.id));
    const sub = document.createElement('div');
    sub.className = 'sub';
    const clip = clipAt(id, time) || (c.figure && walkingAt(id, time) ? 'walking to the next keyframe' : null);
    sub.textContent = `keyframe ${currentKeyframe ?? '–'} · ${fmt(time)}` + (clip ? ` · clip: ${clip}` : '');
    body.append(h, sub);
    const a = activityState(id, currentKeyframe);
    const p = placementState(id, currentKeyframe);
    const dl = document.createElement('dl');
    const st = a || p || {};
    dlRow(dl, 'pose', st.pose);
    dlRow(dl, 'reference', st.reference);
    if (a && a.interaction) {
      const t = a.interaction.target;
      dlRow(dl, 'interaction', a.interaction.verb + (t ? ` → ${targetText(t)}` : ''));
    }
    if (p && Array.isArray(p.position)) {
      dlRow(dl, 'position', p.position.map((v) => v.toFixed(2)).join(', ') + ' m');
      if (typeof p.body_yaw === 'number') dlRow(dl, 'body yaw', deg(p.body_yaw));
      if (typeof p.head_yaw === 'number') dlRow(dl, 'head yaw', deg(p.head_yaw));
      if (typeof p.cost === 'number') dlRow(dl, 'cost', p.cost.toFixed(3));
    }
    if (a && a.path && a.path.length) dlRow(dl, 'path', a.path.join(' → '));
    body.appendChild(dl);
    if (a && a.thought) {
      const th = document.createElement('div');
      th.className = 'thought';
      th.textContent = a.thought;
      body.appendChild(th);
    }
    if (!a && !p) {
      const m = document.createElement('p');
      m.className = 'muted';
      m.textContent = 'no state at this keyframe (activity.json / placement.json)';
      body.appendChild(m);
    }
    $('info').hidden = false;
  }

  function select(id) {
    selected = id && byId[id] ? id : null;
    for (const c of characters) c.label.element.firstChild.classList.toggle('selected', c.id === selected);
    if (selected) showInfo(selected); else $('info').hidden = true;
    updateLabels();
    requestRender();
  }
  $('info-close').addEventListener('click', () => select(null));

  // clicking a character in the 3D view (a click, not the end of an orbit drag)
  const raycaster = new THREE.Raycaster();
  let downAt = null;
  renderer.domElement.addEventListener('pointerdown', (e) => { downAt = [e.clientX, e.clientY]; });
  renderer.domElement.addEventListener('pointerup', (e) => {
    if (!downAt || Math.hypot(e.clientX - downAt[0], e.clientY - downAt[1]) > 5) return;
    const r = renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    raycaster.setFromCamera(ndc, camera);
    const shown = characters.filter((c) => c.root.visible);
    // a skinned mesh keeps the bounds it was first measured in: measure them in today's pose
    for (const c of shown) for (const b of c.bodies || []) { b.computeBoundingBox(); b.computeBoundingSphere(); }
    const hits = raycaster.intersectObjects(shown.flatMap((c) => [c.root, ...(c.bodies || [])]), true);
    if (!hits.length) return;
    const owner = hits[0].object.userData.vgactCharacter;
    if (owner) { select(owner); return; }
    for (let n = hits[0].object; n; n = n.parent) {
      const c = characters.find((x) => x.root === n);
      if (c) { select(c.id); return; }
    }
  });

  // the top-down plan of the current keyframe
  function updatePlan() {
    if ($('plan-panel').hidden) return;
    const rel = currentKeyframe !== null ? RUN.plans[String(currentKeyframe)] : null;
    const img = $('plan-img');
    $('plan-caption').textContent = currentKeyframe !== null ? `keyframe ${currentKeyframe}` : '';
    if (rel) {
      const src = 'run/' + rel;
      if (img.getAttribute('src') !== src) img.src = src;
      img.hidden = false;
      $('plan-missing').hidden = true;
    } else {
      img.hidden = true;
      img.removeAttribute('src');
      const m = $('plan-missing');
      m.textContent = placement ? `no plan for keyframe ${currentKeyframe}` : 'no plans yet — run \u2018vgact place\u2019';
      m.hidden = false;
    }
  }

  function toggle(btn, panel, after) {
    btn.addEventListener('click', () => {
      const on = btn.getAttribute('aria-pressed') !== 'true';
      btn.setAttribute('aria-pressed', String(on));
      panel.hidden = !on;
      if (after) after(on);
    });
  }
  toggle($('toggle-plan'), $('plan-panel'), () => updatePlan());
  toggle($('toggle-views'), $('views-panel'));

  function buildViews() {
    const grid = $('views-grid');
    $('views-caption').textContent = RUN.views.length ? `(${RUN.views.length})` : '';
    if (!RUN.views.length) {
      const p = document.createElement('p');
      p.className = 'muted';
      p.textContent = 'no Set-of-Mark views — run \u2018vgact render-views\u2019';
      grid.appendChild(p);
      return;
    }
    for (const v of RUN.views) {
      const fig = document.createElement('figure');
      const img = document.createElement('img');
      img.loading = 'eager';
      img.alt = `view ${v.index}`;
      img.src = 'run/' + v.image;
      const cap = document.createElement('figcaption');
      cap.textContent = `view ${v.index}: ${v.marks.join(', ')}`;
      cap.title = cap.textContent;
      fig.append(img, cap);
      fig.addEventListener('click', () => {
        $('lightbox-img').src = img.src;
        $('lightbox-caption').textContent = cap.textContent;
        $('lightbox').hidden = false;
      });
      grid.appendChild(fig);
    }
  }
  $('lightbox').addEventListener('click', () => { $('lightbox').hidden = true; });

  // Walls are cut at WALL_CUT m by default (a doll's-house view: the rooms and the people in
  // them seen from above, the walls still marking the rooms); the button cycles cut, full, off.
  const WALL_CUT = 1.0;
  const wallsBtn = $('toggle-walls');
  const wallClip = new THREE.Plane(new THREE.Vector3(0, 0, -1), WALL_CUT);   // keeps z <= WALL_CUT
  renderer.localClippingEnabled = true;
  let wallNodes = [];
  let wallMode = 'cut';
  function prepareWalls() {
    const seen = new Set();
    for (const n of wallNodes) {
      n.traverse((m) => {
        if (!m.isMesh || seen.has(m)) return;
        seen.add(m);
        const mats = (Array.isArray(m.material) ? m.material : [m.material]).map((x) => {
          const c = x.clone();   // a material may be shared with furniture: clip only the walls
          c.side = THREE.DoubleSide;
          return c;
        });
        m.material = Array.isArray(m.material) ? mats : mats[0];
        m.userData.wallMaterials = mats;
      });
    }
  }
  function setWallMode(mode) {
    wallMode = mode;
    for (const n of wallNodes) {
      n.visible = mode !== 'off';
      n.traverse((m) => {
        for (const x of m.userData.wallMaterials || []) { x.clippingPlanes = mode === 'cut' ? [wallClip] : null; x.needsUpdate = true; }
      });
    }
    wallsBtn.textContent = { cut: 'Walls: cut', full: 'Walls: full', off: 'Walls: off' }[mode];
    wallsBtn.setAttribute('aria-pressed', String(mode !== 'off'));
    requestRender();
  }
  wallsBtn.addEventListener('click', () => setWallMode({ cut: 'full', full: 'off', off: 'cut' }[wallMode]));

  // ------------------------------------------------------------------------------------------
  // Main

  function frameCamera() {
    const box = new THREE.Box3();
    world.updateMatrixWorld(true);
    world.traverse((n) => { if (n.isMesh && n.visible) box.expandByObject(n); });
    if (box.isEmpty()) box.set(new THREE.Vector3(-2, -2, 0), new THREE.Vector3(2, 2, 2));
    box.max.z = Math.min(box.max.z, Math.max(box.min.z + 0.5, 1.8));   // walls are cut; people are < 2 m
    const center = box.getCenter(new THREE.Vector3());
    const target = new THREE.Vector3(center.x, center.y, Math.min(center.z, 0.5));
    // from the south (-y) and a little east, 60 degrees above the floor
    const el = (60 * Math.PI) / 180, az = (12 * Math.PI) / 180;
    const dir = new THREE.Vector3(Math.sin(az) * Math.cos(el), -Math.cos(az) * Math.cos(el), Math.sin(el));
    const corners = [];
    for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y]) for (const z of [box.min.z, box.max.z]) corners.push(new THREE.Vector3(x, y, z));
    const fits = (d) => {
      camera.position.copy(target).addScaledVector(dir, d);
      camera.lookAt(target);
      camera.updateMatrixWorld(true);
      // leave room for the title bar at the top and the panels at the sides
      return corners.every((c) => {
        if (c.clone().applyMatrix4(camera.matrixWorldInverse).z > -0.1) return false;   // behind the camera
        const v = c.clone().project(camera);
        return Math.abs(v.x) < 0.95 && v.y < 0.84 && v.y > -0.95;
      });
    };
    let lo = 0.5, hi = 2000;
    for (let i = 0; i < 40; i++) { const mid = (lo + hi) / 2; if (fits(mid)) hi = mid; else lo = mid; }
    const dist = hi;
    controls.target.copy(target);
    camera.position.copy(target).addScaledVector(dir, dist);
    camera.near = Math.max(0.02, dist / 500);
    camera.far = dist * 20 + 50;
    camera.updateProjectionMatrix();
    grid.position.x = Math.round(center.x);
    grid.position.y = Math.round(center.y);
    controls.update();
  }

  async function init() {
    resize();
    $('run-name').textContent = RUN.name || '';
    let ids;
    if (RUN.glb) {
      const gltf = await parseGLB(await loadBinary(RUN.glb), RUN.glb);
      const root = gltf.scene;
      root.name = 'animation';
      if (RUN.up === 'y') root.rotation.x = Math.PI / 2;   // glTF's y-up -> vgact's z-up
      world.add(root);
      ids = characterIds(glbCharacterNames(root));
      ids.forEach((id, i) => {
        const node = findCharacterNode(root, id);
        if (!node) { errors.push(`animation.glb has no node named ${id}`); return; }
        if (!roles[id] && node.userData && node.userData.role) roles[id] = node.userData.role;
        const c = { id, role: roles[id] || '', color: colourOf(id, node) || meshColor(node) || PALETTE[i % PALETTE.length], root: node };
        characters.push(c);
      });
      root.traverse((n) => {
        // a skinned body's bounds are its bind pose at the origin: never cull it by them; it is
        // a scene root of its own, so find its character through its skeleton's hips
        if (n.isSkinnedMesh) {
          n.frustumCulled = false;
          for (let b = n.skeleton && n.skeleton.bones[0]; b; b = b.parent) {
            const c = characters.find((x) => x.root === b);
            if (c) { (c.bodies = c.bodies || []).push(n); n.userData.vgactCharacter = c.id; break; }
          }
        }
        if (/ceiling/i.test(n.name)) n.visible = false;
        else if (/^wall/i.test(n.name) || (n.userData && n.userData.kind === 'wall')) wallNodes.push(n);
      });
      if (gltf.animations.length) {
        mixer = new THREE.AnimationMixer(root);
        actions = gltf.animations.map((clip) => {
          const a = mixer.clipAction(clip);
          a.setLoop(THREE.LoopOnce, 1);
          a.clampWhenFinished = true;
          a.play();
          return a;
        });
        duration = Math.max(...gltf.animations.map((c) => c.duration));
      }
      keyframeTimes = keyframeTimesFromAnimation() || {};
      if (!Object.keys(keyframeTimes).length) {
        keyframeIndices.forEach((k, i) => {
          keyframeTimes[k] = keyframeIndices.length > 1 ? (duration * i) / (keyframeIndices.length - 1) : 0;
        });
      }
    } else {
      const sceneGroup = await buildSceneFromJson();
      world.add(sceneGroup);
      sceneGroup.traverse((n) => { if (n.userData && n.userData.kind === 'wall') wallNodes.push(n); });
      ids = placement ? characterIds() : [];
      if (ids.length) {
        const figures = {};
        const figGroup = new THREE.Group();
        figGroup.name = 'characters';
        world.add(figGroup);
        ids.forEach((id, i) => {
          const color = PALETTE[i % PALETTE.length];
          const f = makeFigure(id, color);
          figures[id] = f;
          figGroup.add(f.root);
          characters.push({ id, role: roles[id] || '', color, root: f.root, figure: f });
        });
        const made = placementClip(figures, ids);
        keyframeTimes = made.keyframeTimes;
        duration = made.clip.duration;
        mixer = new THREE.AnimationMixer(figGroup);
        const a = mixer.clipAction(made.clip);
        a.setLoop(THREE.LoopOnce, 1);
        a.clampWhenFinished = true;
        a.play();
        actions = [a];
      } else {
        keyframeIndices.forEach((k) => { keyframeTimes[k] = 0; });
      }
    }
    for (const c of characters) { byId[c.id] = c; c.label = makeLabel(c); }
    slider.max = String(duration || 0);
    slider.step = String(duration > 0 ? Math.min(0.01, duration / 1000) : 1);
    slider.disabled = playBtn.disabled = !(duration > 0);
    const tp = $('toggle-plan');
    tp.disabled = !Object.keys(RUN.plans).length && !placement;
    buildTicks();
    buildViews();
    wallsBtn.disabled = !wallNodes.length;
    prepareWalls();
    setWallMode('cut');
    const notes = [];
    notes.push(`${characters.length} character${characters.length === 1 ? '' : 's'}`);
    if (keyframeIndices.length) notes.push(`${keyframeIndices.length} keyframes`);
    if (!RUN.glb && characters.length) notes.push('straight-line preview from placement.json');
    if (RUN.missing && RUN.missing.length) notes.push('not yet: ' + RUN.missing.map((m) => m.split(' ')[0]).join(', '));
    $('status').textContent = notes.join(' · ');
    $('status').title = (RUN.missing || []).join('\n');
    frameCamera();
    seek(0);
    render();
  }

  // Labels of characters side by side would overlap: lift each one above those below it.
  function declutterLabels() {
    const w = renderer.domElement.clientWidth, h = renderer.domElement.clientHeight;
    const items = [];
    for (const c of characters) {
      if (!c.label.visible) continue;
      const el = c.label.element.firstChild;
      const v = c.label.position.clone().project(camera);
      items.push({ el, x: ((v.x + 1) / 2) * w, y: ((1 - v.y) / 2) * h, w: el.offsetWidth, h: el.offsetHeight, dy: 0 });
    }
    items.sort((a, b) => b.y - a.y);
    const placed = [];
    for (const it of items) {
      for (let moved = true, n = 0; moved && n < 50; n++) {
        moved = false;
        for (const p of placed) {
          const top = it.y - it.dy, ptop = p.y - p.dy;
          if (Math.abs(it.x - p.x) < (it.w + p.w) / 2 + 2 && Math.abs(top - ptop) < (it.h + p.h) / 2 + 1) {
            it.dy = it.y - ptop + (it.h + p.h) / 2 + 2;
            moved = true;
          }
        }
      }
      placed.push(it);
      it.el.style.transform = it.dy > 0.5 ? `translateY(${-it.dy.toFixed(1)}px)` : '';
    }
  }

  function render() {
    renderer.render(scene, camera);
    labelRenderer.render(scene, camera);
    declutterLabels();
    needsRender = false;
  }

  let lastFrame = performance.now();
  function frame(now) {
    requestAnimationFrame(frame);
    if (playing) {
      const dt = Math.min(0.1, (now - lastFrame) / 1000);
      if (time + dt >= duration) { seek(duration); setPlaying(false); } else seek(time + dt);
    }
    lastFrame = now;
    if (needsRender) render();
  }

  // ------------------------------------------------------------------------------------------
  // The test hook: window.vgactViewer

  const round = (v) => Math.round(v * 1e4) / 1e4;
  Object.assign(api, {
    /** [{id, role}] of the characters in the page. */
    characters: () => characters.map((c) => ({ id: c.id, role: c.role })),
    /** {id: [x, y, z]}: each character's root, in vgact's world frame (z-up, metres). */
    characterPositions() {
      world.updateMatrixWorld(true);
      const out = {};
      for (const c of characters) out[c.id] = c.root.getWorldPosition(new THREE.Vector3()).toArray().map(round);
      return out;
    },
    /** {id: {bodies, bones}}: each character's skinned meshes and their joints (animation.glb's rig). */
    skinnedBodies() {
      const out = {};
      for (const c of characters) {
        const b = c.bodies || [];
        out[c.id] = { bodies: b.length, bones: b.reduce((n, m) => n + m.skeleton.bones.length, 0) };
      }
      return out;
    },
    /** The centre [x, y, z] of a character's skinned body as drawn now (vgact's frame), or null. */
    bodyCentre(id) {
      const c = byId[id];
      if (!c || !(c.bodies || []).length) return null;
      world.updateMatrixWorld(true);
      const box = new THREE.Box3();
      for (const b of c.bodies) { b.computeBoundingBox(); box.union(b.boundingBox.clone().applyMatrix4(b.matrixWorld)); }
      const inv = new THREE.Matrix4().copy(world.matrixWorld).invert();
      return box.getCenter(new THREE.Vector3()).applyMatrix4(inv).toArray().map(round);
    },
    /** Client pixel [x, y] of a character's middle (for clicking it in the 3D view). */
    screenPosition(id) {
      const c = byId[id];
      if (!c) return null;
      tmpBox.setFromObject(c.root);
      for (const b of c.bodies || []) {  // a skinned body: its bounds in the current pose
        b.updateMatrixWorld(true);
        b.computeBoundingBox();
        tmpBox.union(b.boundingBox.clone().applyMatrix4(b.matrixWorld));
      }
      const v = tmpBox.getCenter(new THREE.Vector3()).project(camera);
      const r = renderer.domElement.getBoundingClientRect();
      return [r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height];
    },
    setTime: (t) => { setPlaying(false); seek(t); },
    time: () => time,
    duration: () => duration,
    keyframes: () => keyframeIndices.map((k) => ({ index: k, time: keyframeTimes[k] })),
    currentKeyframe: () => currentKeyframe,
    select: (id) => select(id),
    selected: () => selected,
    playing: () => playing,
    up: () => RUN.up,
    /** Vertices drawn for the scene object named ``name`` (its mesh, dressed shape or box), or null. */
    objectVertices(name) {
      const node = world.getObjectByName(name);
      if (!node) return null;
      let n = 0;
      node.traverse((m) => { if (m.isMesh) n += m.geometry.attributes.position.count; });
      return n;
    },
    /** Render now and read the canvas: share of pixels that differ from the background. */
    canvasStats() {
      render();
      const gl = renderer.getContext();
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      const px = new Uint8Array(w * h * 4);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      const ref = [223, 227, 232];   // BACKGROUND (#dfe3e8) as the canvas shows it
      let differ = 0;
      const colors = new Set();
      for (let i = 0; i < px.length; i += 4) {
        if (Math.abs(px[i] - ref[0]) + Math.abs(px[i + 1] - ref[1]) + Math.abs(px[i + 2] - ref[2]) > 24) differ++;
        colors.add((px[i] >> 4) << 8 | (px[i + 1] >> 4) << 4 | (px[i + 2] >> 4));
      }
      return { width: w, height: h, nonBackground: differ / (w * h), colors: colors.size };
    },
  });

  init().then(() => {
    api.ready = true;
    requestAnimationFrame(frame);
  }).catch((e) => {
    console.error(e);
    fatal(`could not show the run: ${(e && e.message) || e}`);
  });
})();
