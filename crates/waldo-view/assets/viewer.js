// waldo view: draws a waldo-session/1 document with three.js (Sec. 6.2 of the thesis):
// the commanded hand as lines, the virtual hand as cylispheres, the object (and its
// true pose as a ghost), contacts and their forces, the robot with its fingertip
// paths (with its palm, and for a planar explorer the outline it has measured, drawn in
// its own estimate of the object's frame beside the true object), and a URDF robot hand link by link (its OBJ and STL meshes fetched from the
// server's /mesh/ routes, its boxes, cylinders, spheres and capsules drawn as such); a
// timeline scrubs and plays the session at any speed. While the session is live (`done`
// false) the page polls /session.json?since=N for new frames.
//
// For tests and scripts: ?frame=N (or ?t=S) sets the timeline, ?play=1 plays,
// ?speed=X, ?follow=0. The page reports on <body data-…> and in #state (JSON):
// status (loading | ready | error), frame, frames, hand segments, virtual capsules,
// objects, contacts, robot links, the object's position and its position on screen, the
// measured outline's points and the frame's label, and
// for a URDF robot hand: links posed, mesh objects drawn from files, mesh files still
// loading and failed, and the position in the view of every link that has no child
// link (the fingertips); and where the object the robot holds is in the view.
import * as THREE from '/three.module.js';

const params = new URLSearchParams(location.search);
const el = (id) => document.getElementById(id);
const body = document.body;

function fail(msg) {
  body.dataset.status = 'error';
  const e = el('error');
  e.hidden = false;
  e.textContent = msg;
  publish();
}

// ---------------------------------------------------------------- scene
let renderer;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true });
} catch (e) {
  fail('WebGL is not available in this browser: ' + e.message);
  throw e;
}
renderer.setPixelRatio(window.devicePixelRatio || 1);
const webglVersion = renderer.getContext().getParameter(renderer.getContext().VERSION);
el('view').appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef0f3);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(-200, 500, 300);
scene.add(sun);

const camera = new THREE.PerspectiveCamera(40, 1, 1, 20000);
camera.up.set(1, 0, 0); // the fingers point up the screen (base frame x)
const controls = new THREE.OrbitControls(camera, renderer.domElement);
controls.enableDamping = false;
let dirty = true; // something changed since the last drawing
controls.addEventListener('change', () => { dirty = true; });

// The hand's base frame: x along the index metacarpal, y out of the palm, z to the thumb.
const world = new THREE.Group();
scene.add(world);
const grid = new THREE.GridHelper(600, 15, 0xc4c8cf, 0xdde0e4);
grid.position.y = -60; // a floor behind the back of the hand, in the x–z plane
world.add(grid);
world.add(new THREE.AxesHelper(25));

// Materials.
const M = {
  commanded: new THREE.LineBasicMaterial({ color: 0x111111 }),
  joints: new THREE.PointsMaterial({ color: 0x111111, size: 5, sizeAttenuation: false }),
  virtual: new THREE.MeshLambertMaterial({ color: 0xe2b48c, transparent: true, opacity: 0.5, depthWrite: false }),
  object: new THREE.MeshLambertMaterial({ color: 0xe8772e, transparent: true, opacity: 0.55, depthWrite: false }),
  objectWire: new THREE.LineBasicMaterial({ color: 0xa84a0e, transparent: true, opacity: 0.45 }),
  truth: new THREE.LineBasicMaterial({ color: 0x666666, transparent: true, opacity: 0.5 }),
  contact: new THREE.MeshBasicMaterial({ color: 0xd62728 }),
  robot: new THREE.MeshLambertMaterial({ color: 0x3d6db5 }),
  robotTip: new THREE.MeshLambertMaterial({ color: 0x23457a }),
  pathAll: new THREE.LineBasicMaterial({ color: 0x3d6db5, transparent: true, opacity: 0.3 }),
  pathDone: new THREE.LineBasicMaterial({ color: 0x1b3f8f }),
  handMesh: new THREE.MeshLambertMaterial({ color: 0x6f86a8, side: THREE.DoubleSide }),
  handShape: new THREE.MeshLambertMaterial({ color: 0x4d6a96 }),
  palm: new THREE.MeshLambertMaterial({ color: 0x8c8c8c }),
  // Drawn over the (see-through) object, whichever side it is seen from.
  feature: new THREE.MeshBasicMaterial({ color: 0xc51b7d }),
  measured: new THREE.PointsMaterial({ color: 0x1a9850, size: 4, sizeAttenuation: false, depthTest: false, transparent: true }),
};
const unitSphere = new THREE.SphereGeometry(1, 20, 14);
const unitCylinder = new THREE.CylinderGeometry(1, 1, 1, 20, 1, true);
const Y = new THREE.Vector3(0, 1, 0);

// Instanced shapes: one draw call per kind and material, however many are drawn.
const tmpM = new THREE.Matrix4(), tmpQ = new THREE.Quaternion(), tmpV = new THREE.Vector3(), tmpS = new THREE.Vector3();
class Instanced {
  constructor(parent, geometry, material) { this.parent = parent; this.geometry = geometry; this.material = material; this.n = 0; this.alloc(16); }
  alloc(cap) {
    const old = this.mesh;
    this.mesh = new THREE.InstancedMesh(this.geometry, this.material, cap);
    this.mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.mesh.frustumCulled = false;
    this.mesh.count = 0;
    if (old) {
      for (let i = 0; i < this.n; i++) { old.getMatrixAt(i, tmpM); this.mesh.setMatrixAt(i, tmpM); }
      this.parent.remove(old);
      old.dispose();
    }
    this.parent.add(this.mesh);
    this.cap = cap;
  }
  begin() { this.n = 0; }
  push(m) { if (this.n === this.cap) this.alloc(this.cap * 2); this.mesh.setMatrixAt(this.n++, m); }
  end() { this.mesh.count = this.n; this.mesh.instanceMatrix.needsUpdate = true; }
}

// Balls of any radius.
class Balls extends Instanced {
  constructor(parent, material) { super(parent, unitSphere, material); }
  add(x, y, z, r) { this.push(tmpM.makeScale(r, r, r).setPosition(x, y, z)); }
}

// Cylispheres (Sec. 6.2): a cylinder of radius r from a to b with a ball on each end.
class Cylispheres {
  constructor(parent, material) { this.balls = new Balls(parent, material); this.cyl = new Instanced(parent, unitCylinder, material); this.n = 0; }
  begin() { this.balls.begin(); this.cyl.begin(); this.n = 0; }
  add(ax, ay, az, bx, by, bz, r) {
    this.balls.add(ax, ay, az, r);
    this.balls.add(bx, by, bz, r);
    tmpV.set(bx - ax, by - ay, bz - az);
    const len = tmpV.length();
    if (len > 1e-6) {
      tmpQ.setFromUnitVectors(Y, tmpV.divideScalar(len));
      tmpV.set((ax + bx) / 2, (ay + by) / 2, (az + bz) / 2);
      this.cyl.push(tmpM.compose(tmpV, tmpQ, tmpS.set(r, len, r)));
    }
    this.n++;
  }
  end() { this.balls.end(); this.cyl.end(); }
}

// A pool of arrows, shown as needed per frame.
class Arrows {
  constructor(parent) { this.parent = parent; this.items = []; this.n = 0; }
  begin() { this.n = 0; }
  add(p, v, len) {
    if (this.n === this.items.length) { const a = new THREE.ArrowHelper(Y, new THREE.Vector3(), 10, 0xd62728); this.parent.add(a); this.items.push(a); }
    const a = this.items[this.n++];
    a.position.set(p[0], p[1], p[2]);
    a.setDirection(v);
    a.setLength(len, Math.min(8, len * 0.35), Math.min(5, len * 0.2));
    a.visible = true;
  }
  end() { for (let i = this.n; i < this.items.length; i++) this.items[i].visible = false; }
}

// Layers.
const layer = {
  commanded: new THREE.Group(), virtual: new THREE.Group(), object: new THREE.Group(),
  truth: new THREE.Group(), contacts: new THREE.Group(), robot: new THREE.Group(),
  robotHand: new THREE.Group(), measured: new THREE.Group(),
};
for (const g of Object.values(layer)) world.add(g);

const handGeom = new THREE.BufferGeometry();
const handLines = new THREE.LineSegments(handGeom, M.commanded);
const handPoints = new THREE.Points(handGeom, M.joints);
handLines.frustumCulled = false;
handPoints.frustumCulled = false;
layer.commanded.add(handLines, handPoints);
let handCapacity = 0;

const virtualHand = new Cylispheres(layer.virtual, M.virtual);
const contactDots = new Balls(layer.contacts, M.contact);
const contactArrows = new Arrows(layer.contacts);

// The robot lives in its own frame, placed in the view by header.robot.placement.
const robotFrame = new THREE.Group();
layer.robot.add(robotFrame);
const robotLinks = new Cylispheres(robotFrame, M.robot);
const robotTips = new Balls(robotFrame, M.robotTip);
// What the robot holds and its contacts: in the planar robot's frame, or for a URDF hand
// alone in the hand's root frame (header.robot_hand.placement).
const heldFrame = new THREE.Group();
layer.robot.add(heldFrame);
const robotContactDots = new Balls(heldFrame, M.contact);
const robotContactArrows = new Arrows(heldFrame);
let robotPaths = []; // per finger: {all: Line, done: Line}
let palmMesh = null;

// What the robot has measured, in the frame it estimates its object to be in (placed in
// the robot's frame by each frame's robot_estimate): the outline's points and the axes.
const measuredRobot = new THREE.Group();
layer.measured.add(measuredRobot);
const estimateFrame = new THREE.Group();
measuredRobot.add(estimateFrame);
let estimateAxes = null;
const featureDots = new Balls(estimateFrame, M.feature);
let measuredGens = []; // Points objects, one per run of frames that only add points
let measuredAt = []; // per frame: [generation, points]
let measuredFrames = 0;

// The URDF robot hand: its root frame placed by header.robot_hand.placement, one group per
// link posed in that frame by each frame's robot_hand, each link's visuals inside.
const handRoot = new THREE.Group();
layer.robotHand.add(handRoot);
let handLinks = []; // per link: a Group
let handLeaves = []; // indices of the links that are no link's parent
const meshCache = new Map(); // url → Promise of a list of BufferGeometry
const meshLoads = { pending: 0, failed: 0, notes: [] };

// The geometries of one mesh file, fetched once whatever the number of visuals using it.
function meshGeometries(url, format) {
  if (!meshCache.has(url)) {
    meshLoads.pending++;
    const p = new Promise((resolve, reject) => {
      if (format === 'stl') {
        new THREE.STLLoader().load(url, (g) => resolve([g]), undefined, reject);
      } else {
        new THREE.OBJLoader().load(url, (group) => {
          const list = [];
          group.traverse((o) => { if (o.isMesh) list.push(o.geometry); });
          resolve(list);
        }, undefined, reject);
      }
    }).then((list) => { meshLoads.pending--; dirty = true; return list; }, (e) => {
      const note = 'mesh ' + url + ' could not be loaded (' + (e && e.message ? e.message : e) + '): not drawn';
      meshLoads.pending--; meshLoads.failed++; meshLoads.notes.push(note); dirty = true;
      noteSource(note);
      return [];
    });
    meshCache.set(url, p);
  }
  return meshCache.get(url);
}

// A URDF primitive in its own frame (cylinders and capsules along z, as in URDF).
function shapeGeometry(v) {
  switch (v.shape) {
    case 'box': return new THREE.BoxGeometry(v.size[0], v.size[1], v.size[2]);
    case 'sphere': return new THREE.SphereGeometry(v.radius, 20, 14);
    case 'cylinder': return new THREE.CylinderGeometry(v.radius, v.radius, v.length, 24).rotateX(Math.PI / 2);
    case 'capsule':
      if (!(v.length > 1e-6)) return new THREE.SphereGeometry(v.radius, 20, 14);
      return new THREE.CapsuleGeometry(v.radius, v.length, 6, 16).rotateX(Math.PI / 2);
    default: return null;
  }
}

function rebuildRobotHand(rh) {
  for (const g of handLinks) handRoot.remove(g);
  handLinks = [];
  handLeaves = [];
  if (!rh) return;
  setPose(handRoot, rh.placement || [0, 0, -200, 0.5, 0.5, 0.5, 0.5]);
  const isParent = new Set(rh.links.map((l) => l.parent).filter((p) => p !== undefined && p !== null));
  rh.links.forEach((link, i) => {
    const g = new THREE.Group();
    g.name = link.name;
    g.visible = false;
    for (const v of link.visuals || []) {
      const vg = new THREE.Group();
      setPose(vg, v.origin || [0, 0, 0, 1, 0, 0, 0]);
      if (v.shape === 'mesh') {
        const sc = v.scale || [1, 1, 1];
        vg.scale.set(sc[0], sc[1], sc[2]);
        meshGeometries(v.url, v.format).then((list) => {
          for (const geom of list) {
            const m = new THREE.Mesh(geom, M.handMesh);
            m.userData.fromFile = true;
            vg.add(m);
          }
          dirty = true;
          publish(); // a test reading the page sees the mesh as soon as it is drawn
        });
      } else {
        const geom = shapeGeometry(v);
        if (geom) vg.add(new THREE.Mesh(geom, M.handShape));
      }
      g.add(vg);
    }
    handRoot.add(g);
    handLinks.push(g);
    if (!isParent.has(i)) handLeaves.push(i);
  });
}

function noteSource(text) {
  const li = document.createElement('li');
  li.textContent = text;
  el('sources').appendChild(li);
}

// Objects: the (tracked) object, its true pose, and the robot's object.
let objectMesh = null, truthMesh = null, robotObjectMesh = null;

function objectGeometry(o) {
  if (!o) return null;
  switch (o.shape) {
    case 'sphere': return new THREE.SphereGeometry(o.radius, 36, 24);
    case 'ellipsoid': { const g = new THREE.SphereGeometry(1, 36, 24); g.scale(o.radii[0], o.radii[1], o.radii[2]); return g; }
    case 'cylinder': { const g = new THREE.CylinderGeometry(o.radius, o.radius, 2 * o.half_length, 36); g.rotateX(Math.PI / 2); return g; }
    case 'box': {
      const [a, b, c] = o.half_extents;
      const r = Math.min(o.corner_radius || 0, a, b, c);
      return r > 0 ? new THREE.RoundedBoxGeometry(2 * a, 2 * b, 2 * c, 4, r) : new THREE.BoxGeometry(2 * a, 2 * b, 2 * c);
    }
    case 'outline': {
      const p = o.points || [];
      const shape = new THREE.Shape();
      for (let i = 0; i + 1 < p.length; i += 2) { if (i === 0) shape.moveTo(p[0], p[1]); else shape.lineTo(p[i], p[i + 1]); }
      const depth = Math.max(0.01, 2 * (o.half_length || 0));
      const g = new THREE.ExtrudeGeometry(shape, { depth, bevelEnabled: false, curveSegments: 1 });
      g.translate(0, 0, -depth / 2);
      return g;
    }
    default: return null;
  }
}

function objectSize(o) {
  if (!o) return 10;
  switch (o.shape) {
    case 'sphere': return o.radius;
    case 'ellipsoid': return Math.max(...o.radii);
    case 'cylinder': return Math.max(o.radius, o.half_length);
    case 'box': return Math.max(...o.half_extents);
    case 'outline': { let m = 1; for (const v of o.points || []) m = Math.max(m, Math.abs(v)); return m; }
    default: return 10;
  }
}

// A solid, see-through object with a wire mesh and its own axes (so rotation shows).
function makeObject(o, parent, ghost) {
  const g = new THREE.Group();
  const geom = objectGeometry(o);
  const size = objectSize(o);
  if (geom) {
    if (!ghost) g.add(new THREE.Mesh(geom, M.object));
    // Lines that turn with the object: meridians and parallels every 30° on round
    // shapes, the edges of the others.
    let lines;
    if (o.shape === 'sphere' || o.shape === 'ellipsoid') {
      const coarse = new THREE.SphereGeometry(1, 12, 6);
      if (o.shape === 'sphere') coarse.scale(o.radius, o.radius, o.radius); else coarse.scale(o.radii[0], o.radii[1], o.radii[2]);
      lines = new THREE.WireframeGeometry(coarse);
    } else {
      lines = new THREE.EdgesGeometry(geom, 20);
    }
    g.add(new THREE.LineSegments(lines, ghost ? M.truth : M.objectWire));
  } else {
    g.add(new THREE.Mesh(new THREE.SphereGeometry(4, 12, 8), M.object));
  }
  if (!ghost) g.add(new THREE.AxesHelper(size * 1.25));
  g.visible = false;
  parent.add(g);
  return g;
}

function setPose(obj, p) {
  obj.position.set(p[0], p[1], p[2]);
  obj.quaternion.set(p[4], p[5], p[6], p[3]).normalize(); // [w, x, y, z] → three's (x, y, z, w)
  obj.visible = true;
}

// ---------------------------------------------------------------- session
const S = { framed: false, header: null, headerKey: '', robotHandKey: 'null', frames: [], done: true, frame: 0, playing: false, speed: 1, simT: 0, follow: true, forceScale: 1 };

function rebuildHeader(h) {
  const key = JSON.stringify({ o: h.object, r: h.robot, rh: h.robot_hand });
  el('title').textContent = h.title || 'waldo view';
  document.title = (h.title ? h.title + ' — ' : '') + 'waldo view';
  el('sources').replaceChildren(...(h.sources || []).map((s) => { const li = document.createElement('li'); li.textContent = s; return li; }));
  for (const n of meshLoads.notes) noteSource(n);
  if (key === S.headerKey) return;
  S.headerKey = key;
  const rhKey = JSON.stringify(h.robot_hand || null);
  if (rhKey !== S.robotHandKey) { S.robotHandKey = rhKey; rebuildRobotHand(h.robot_hand); }
  for (const m of [objectMesh, truthMesh, robotObjectMesh]) if (m) m.parent.remove(m);
  objectMesh = makeObject(h.object, layer.object, false);
  truthMesh = makeObject(h.object, layer.truth, true);
  const held = h.robot && h.robot.object_radius ? { shape: 'sphere', radius: h.robot.object_radius } : h.object;
  robotObjectMesh = makeObject(held, heldFrame, false);
  if (h.robot && h.robot.placement) { setPose(robotFrame, h.robot.placement); setPose(measuredRobot, h.robot.placement); }
  const heldPose = (h.robot && h.robot.placement) || (!h.robot && h.robot_hand && h.robot_hand.placement) || [0, 0, 0, 1, 0, 0, 0];
  setPose(heldFrame, heldPose);
  if (palmMesh) { robotFrame.remove(palmMesh); palmMesh = null; }
  const pm = h.robot && h.robot.palm;
  if (pm) {
    // A slab 3 mm thick below the palm's segment (on its right going from its first point).
    const dx = pm[2] - pm[0], dy = pm[3] - pm[1], len = Math.hypot(dx, dy) || 1;
    const depth = held && held.shape === 'outline' ? 2 * held.half_length + 10 : 40;
    palmMesh = new THREE.Mesh(new THREE.BoxGeometry(len, 3, depth), M.palm);
    palmMesh.position.set((pm[0] + pm[2]) / 2 + 1.5 * dy / len, (pm[1] + pm[3]) / 2 - 1.5 * dx / len, 0);
    palmMesh.rotation.z = Math.atan2(dy, dx);
    robotFrame.add(palmMesh);
  }
  if (estimateAxes) estimateFrame.remove(estimateAxes);
  estimateAxes = new THREE.AxesHelper(objectSize(held) * 0.8);
  estimateFrame.add(estimateAxes);
}

// The measured outline frame by frame: a frame adds points to the previous frame's, or
// keeps only the first `measured_keep` of them and adds its own (a new generation).
function rebuildMeasured() {
  if (measuredFrames === S.frames.length) return;
  let gen = measuredGens.length ? measuredGens.length - 1 : -1;
  let pts = gen >= 0 ? measuredGens[gen].userData.pts : [];
  const start = measuredAt.length ? measuredFrames : 0;
  if (start === 0) { for (const g of measuredGens) estimateFrame.remove(g); measuredGens = []; measuredAt = []; gen = -1; pts = []; }
  const touched = new Set();
  const newGen = (from) => {
    const g = new THREE.Points(new THREE.BufferGeometry(), M.measured);
    g.frustumCulled = false;
    g.renderOrder = 10;
    g.userData.pts = from;
    g.visible = false;
    estimateFrame.add(g);
    measuredGens.push(g);
    return measuredGens.length - 1;
  };
  for (let i = start; i < S.frames.length; i++) {
    const f = S.frames[i];
    if (gen < 0 || f.measured_keep != null) {
      const keep = f.measured_keep != null ? Math.min(pts.length / 3, f.measured_keep) : 0;
      pts = gen < 0 ? [] : pts.slice(0, keep * 3);
      gen = newGen(pts);
    }
    const m = f.measured || [];
    for (let j = 0; j + 1 < m.length; j += 2) pts.push(m[j], m[j + 1], 0);
    if (m.length) touched.add(gen);
    measuredAt.push([gen, pts.length / 3]);
  }
  for (const gi of touched.add(gen)) {
    if (gi < 0) continue;
    const g = measuredGens[gi];
    g.geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(g.userData.pts), 3));
  }
  measuredFrames = S.frames.length;
}

function rebuildDerived() {
  // Line buffer big enough for the frame with most hand segments.
  let maxSeg = 0, maxF = 0;
  for (const f of S.frames) {
    let n = 0;
    for (const l of f.commanded || []) n += Math.max(0, l.length / 3 - 1);
    maxSeg = Math.max(maxSeg, n);
    for (const c of (f.contacts || []).concat(f.robot_contacts || [])) if (c.force) maxF = Math.max(maxF, Math.hypot(...c.force));
  }
  if (maxSeg > handCapacity) {
    handCapacity = maxSeg;
    handGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(maxSeg * 6), 3).setUsage(THREE.DynamicDrawUsage));
  }
  // The largest force is drawn 40 mm long.
  S.forceScale = maxF > 0 ? 40 / maxF : 1;
  // Robot fingertip paths: every frame's chain ends.
  for (const p of robotPaths) { robotFrame.remove(p.all); robotFrame.remove(p.done); }
  robotPaths = [];
  const nf = Math.max(0, ...S.frames.map((f) => (f.robot || []).length));
  for (let k = 0; k < nf; k++) {
    const pts = new Float32Array(S.frames.length * 3);
    let last = null;
    S.frames.forEach((f, i) => {
      const l = (f.robot || [])[k];
      if (l && l.length >= 3) last = l.slice(l.length - 3);
      if (last) pts.set(last, i * 3);
    });
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.BufferAttribute(pts, 3));
    const all = new THREE.Line(geom, M.pathAll);
    const done = new THREE.Line(geom, M.pathDone);
    robotFrame.add(all, done);
    robotPaths.push({ all, done });
  }
  rebuildMeasured();
  el('slider').max = String(Math.max(0, S.frames.length - 1));
}

function frameAt(t) {
  // Last frame with time ≤ t.
  let lo = 0, hi = S.frames.length - 1;
  if (hi < 0) return 0;
  if (t <= S.frames[0].t) return 0;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (S.frames[mid].t <= t) lo = mid; else hi = mid - 1; }
  return lo;
}

const counts = { handSegments: 0, virtual: 0, objects: 0, contacts: 0, robotLinks: 0, robotHandLinks: 0, measured: 0 };

function applyFrame(k) {
  if (!S.frames.length) return;
  dirty = true;
  k = Math.max(0, Math.min(S.frames.length - 1, k | 0));
  S.frame = k;
  const f = S.frames[k];
  const h = S.header || {};

  // Commanded hand.
  let n = 0;
  if (handCapacity > 0) {
    const pos = handGeom.getAttribute('position');
    const a = pos.array;
    for (const l of f.commanded || []) {
      for (let i = 0; i + 5 < l.length; i += 3) {
        for (let j = 0; j < 6; j++) a[n * 6 + j] = l[i + j];
        n++;
      }
    }
    pos.needsUpdate = true;
    handGeom.setDrawRange(0, n * 2);
  }
  counts.handSegments = n;

  // Virtual hand.
  virtualHand.begin();
  for (const c of f.virtual || []) virtualHand.add(...c);
  virtualHand.end();
  counts.virtual = virtualHand.n;

  // Objects.
  counts.objects = 0;
  for (const [mesh, pose] of [[objectMesh, f.object], [truthMesh, f.truth], [robotObjectMesh, f.robot_object]]) {
    if (!mesh) continue;
    if (pose) { setPose(mesh, pose); counts.objects++; } else mesh.visible = false;
  }

  // Contacts and forces.
  const drawContacts = (list, dots, arrows, r) => {
    dots.begin(); arrows.begin();
    for (const c of list || []) {
      dots.add(c.point[0], c.point[1], c.point[2], r);
      if (!c.force) continue;
      const v = tmpV.set(c.force[0], c.force[1], c.force[2]);
      const len = v.length() * S.forceScale;
      if (len >= 0.5) arrows.add(c.point, v.normalize(), len);
    }
    dots.end(); arrows.end();
    return dots.n;
  };
  counts.contacts = drawContacts(f.contacts, contactDots, contactArrows, 2.5) + drawContacts(f.robot_contacts, robotContactDots, robotContactArrows, 3);

  // Robot.
  robotLinks.begin(); robotTips.begin();
  const rr = (h.robot && h.robot.link_radius) || 5;
  (f.robot || []).forEach((l, fi) => {
    for (let i = 0; i + 5 < l.length; i += 3) robotLinks.add(l[i], l[i + 1], l[i + 2], l[i + 3], l[i + 4], l[i + 5], rr);
    if (l.length >= 3) {
      const tr = (h.robot && h.robot.tip_radius && h.robot.tip_radius[fi]) || rr * 1.6;
      robotTips.add(l[l.length - 3], l[l.length - 2], l[l.length - 1], tr);
    }
  });
  robotLinks.end(); robotTips.end();
  counts.robotLinks = robotLinks.n;
  for (const p of robotPaths) p.done.geometry.setDrawRange(0, k + 1);

  // The robot's estimate of its object and the outline measured so far.
  counts.measured = 0;
  if (f.robot_estimate) setPose(estimateFrame, f.robot_estimate); else estimateFrame.visible = false;
  const at = measuredAt[k];
  measuredGens.forEach((g, gi) => {
    g.visible = !!at && at[0] === gi;
    if (g.visible) { g.geometry.setDrawRange(0, at[1]); counts.measured = at[1]; }
  });
  featureDots.begin();
  const fe = f.features || [];
  for (let j = 0; j + 1 < fe.length; j += 2) featureDots.add(fe[j], fe[j + 1], 0, 1.8);
  featureDots.end();
  el('label').textContent = f.label || '';
  el('label').hidden = !f.label;

  // URDF robot hand.
  const rh = f.robot_hand || [];
  counts.robotHandLinks = 0;
  handLinks.forEach((g, i) => {
    if (rh[i]) { setPose(g, rh[i]); counts.robotHandLinks++; } else g.visible = false;
  });

  const slider = el('slider');
  if (String(k) !== slider.value) slider.value = String(k);
  const t0 = S.frames[0].t, tEnd = S.frames[S.frames.length - 1].t;
  el('time').textContent = `t = ${(f.t - t0).toFixed(2)} / ${(tEnd - t0).toFixed(2)} s   frame ${k + 1} / ${S.frames.length}`;
}

// ---------------------------------------------------------------- camera framing
function frameCamera() {
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  const step = Math.max(1, Math.floor(S.frames.length / 40));
  for (let i = 0; i < S.frames.length; i += step) {
    const f = S.frames[i];
    for (const l of f.commanded || []) for (let j = 0; j + 2 < l.length; j += 3) box.expandByPoint(v.set(l[j], l[j + 1], l[j + 2]));
    if (f.object) box.expandByPoint(v.set(f.object[0], f.object[1], f.object[2]));
    for (const l of f.robot || []) for (let j = 0; j + 2 < l.length; j += 3) box.expandByPoint(v.set(l[j], l[j + 1], l[j + 2]).applyMatrix4(robotFrame.matrixWorld));
    for (const p of f.robot_hand || []) box.expandByPoint(v.set(p[0], p[1], p[2]).applyMatrix4(handRoot.matrixWorld));
    if (f.robot_object) box.expandByPoint(v.set(f.robot_object[0], f.robot_object[1], f.robot_object[2]).applyMatrix4(heldFrame.matrixWorld));
  }
  const pm = S.header && S.header.robot && S.header.robot.palm;
  if (pm) for (const j of [0, 2]) box.expandByPoint(v.set(pm[j], pm[j + 1], 0).applyMatrix4(robotFrame.matrixWorld));
  // A session of a planar robot alone is seen square on to the robot's plane, its y up.
  const robotOnly = S.header && S.header.robot && S.frames.length && S.frames.every((f) => !(f.commanded || []).length && !(f.virtual || []).length && !f.object && !(f.robot_hand || []).length);
  if (box.isEmpty()) box.set(new THREE.Vector3(-100, -100, -100), new THREE.Vector3(100, 100, 100));
  const c = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length();
  // From the palm side, a little from the thumb's side and from the wrist.
  let dir = new THREE.Vector3(-0.35, 0.85, 0.4).normalize();
  camera.up.set(1, 0, 0);
  if (robotOnly) {
    const q = robotFrame.getWorldQuaternion(new THREE.Quaternion());
    dir = new THREE.Vector3(0.12, -0.12, 1).normalize().applyQuaternion(q);
    camera.up.set(0, 1, 0).applyQuaternion(q);
  }
  camera.position.copy(c).addScaledVector(dir, size * (robotOnly ? 1.25 : 1.08));
  camera.near = size / 100; camera.far = size * 50;
  camera.updateProjectionMatrix();
  controls.target.copy(c);
  controls.update();
  S.framed = !box.isEmpty() && S.frames.length > 0;
}

function resize() {
  dirty = true;
  const w = window.innerWidth, h = window.innerHeight;
  renderer.setSize(w, h, true);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);

// ---------------------------------------------------------------- state for tests
let fps = 0;
function publish() {
  const f = S.frames[S.frame];
  let objectPos = null, objectScreen = null;
  if (f && f.object && objectMesh) {
    objectPos = f.object.slice(0, 3);
    const p = new THREE.Vector3(...objectPos).applyMatrix4(world.matrixWorld).project(camera);
    objectScreen = [Math.round((p.x + 1) / 2 * window.innerWidth), Math.round((1 - p.y) / 2 * window.innerHeight)];
  }
  // The robot hand: mesh objects drawn from files, and where its end links are in the view.
  let handMeshes = 0;
  layer.robotHand.traverse((o) => { if (o.isMesh && o.userData.fromFile) handMeshes++; });
  world.updateMatrixWorld(true);
  const leaves = {};
  for (const i of handLeaves) {
    const g = handLinks[i];
    if (!g.visible) continue;
    const p = world.worldToLocal(g.getWorldPosition(new THREE.Vector3()));
    leaves[g.name] = [p.x, p.y, p.z].map((x) => Math.round(x * 100) / 100);
  }
  // Where the object the robot holds is in the view (its frame placed in the view).
  let robotObjectPos = null;
  if (robotObjectMesh && robotObjectMesh.visible && f && f.robot_object) {
    const p = world.worldToLocal(robotObjectMesh.getWorldPosition(new THREE.Vector3()));
    robotObjectPos = [p.x, p.y, p.z].map((x) => Math.round(x * 100) / 100);
  }
  const st = {
    status: body.dataset.status, frame: S.frame, frames: S.frames.length, done: S.done,
    handSegments: counts.handSegments, virtualCapsules: counts.virtual, objects: counts.objects,
    contacts: counts.contacts, robotLinks: counts.robotLinks, objectPosition: objectPos, objectScreen, fps,
    robotHandLinks: counts.robotHandLinks, robotHandMeshes: handMeshes, meshesPending: meshLoads.pending,
    meshesFailed: meshLoads.failed, robotHandLeaves: leaves, robotObjectPosition: robotObjectPos,
    measuredPoints: counts.measured, features: featureDots.n, label: (f && f.label) || '', palm: !!palmMesh,
    estimatePosition: f && f.robot_estimate ? f.robot_estimate.slice(0, 3) : null,
    renderMs: Math.round(renderMs * 10) / 10, resolution: scale,
    webgl: webglVersion,
  };
  const d = body.dataset;
  d.frame = st.frame; d.frames = st.frames; d.handSegments = st.handSegments; d.virtualCapsules = st.virtualCapsules;
  d.objects = st.objects; d.contacts = st.contacts; d.robotLinks = st.robotLinks; d.fps = fps;
  d.robotHandLinks = st.robotHandLinks; d.robotHandMeshes = handMeshes; d.meshesPending = meshLoads.pending;
  d.objectPosition = objectPos ? objectPos.join(',') : '';
  d.objectScreen = objectScreen ? objectScreen.join(',') : '';
  el('state').textContent = JSON.stringify(st);
}

// ---------------------------------------------------------------- controls
function setPlaying(p) {
  S.playing = p && S.frames.length > 1;
  el('play').textContent = S.playing ? '❚❚ pause' : '▶ play';
  if (S.playing) {
    if (S.frame >= S.frames.length - 1 && S.done) S.frame = 0;
    S.simT = S.frames[S.frame].t;
  }
}
el('play').addEventListener('click', () => setPlaying(!S.playing));
el('slider').addEventListener('input', (e) => { setPlaying(false); S.follow = false; el('follow').checked = false; applyFrame(+e.target.value); });
el('speed').addEventListener('change', (e) => { S.speed = +e.target.value; });
el('follow').addEventListener('change', (e) => { S.follow = e.target.checked; });
for (const cb of document.querySelectorAll('#layers input')) {
  cb.addEventListener('change', () => { layer[cb.dataset.layer].visible = cb.checked; dirty = true; });
}
window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'SELECT') return;
  if (e.key === ' ') { setPlaying(!S.playing); e.preventDefault(); }
  else if (e.key === 'ArrowRight') { setPlaying(false); applyFrame(S.frame + 1); }
  else if (e.key === 'ArrowLeft') { setPlaying(false); applyFrame(S.frame - 1); }
  else if (e.key === 'Home') applyFrame(0);
  else if (e.key === 'End') applyFrame(S.frames.length - 1);
});

// ---------------------------------------------------------------- render budget
// Once a second one frame is rendered to completion (a one-pixel read waits for it)
// and timed. A renderer
// too slow for 30 Hz (software WebGL, a weak GPU, a huge window) renders at a lower
// resolution until a frame fits in ~25 ms; a fast one comes back to full resolution.
// ?adaptive=0 keeps full resolution.
const adaptive = params.get('adaptive') !== '0';
let scale = 1, probeT = 0, renderMs = 0;
const probePixel = new Uint8Array(4);
function probe() {
  const gl = renderer.getContext();
  const t0 = performance.now();
  renderer.render(scene, camera);
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, probePixel); // waits for the frame
  renderMs = performance.now() - t0;
  if (!adaptive) return;
  const was = scale;
  if (renderMs > 25 && scale > 0.35) scale = Math.max(0.35, scale * 0.75);
  else if (renderMs < 8 && scale < 1) scale = Math.min(1, scale / 0.75);
  if (scale !== was) { renderer.setPixelRatio((window.devicePixelRatio || 1) * scale); resize(); }
}

// ---------------------------------------------------------------- loop
let last = performance.now(), fpsCount = 0, fpsT0 = last, publishT = 0;
function loop(now) {
  const dt = Math.min(0.25, (now - last) / 1000);
  last = now;
  if (S.follow && !S.done && !S.playing && S.frame < S.frames.length - 1) {
    S.chaseAcc = (S.chaseAcc || 0) + dt * Math.max(1, S.chaseRate || 0);
    const step = Math.floor(S.chaseAcc);
    if (step >= 1) { S.chaseAcc -= step; applyFrame(Math.min(S.frames.length - 1, S.frame + step)); }
  }
  if (S.playing && S.frames.length) {
    S.simT += dt * S.speed;
    const k = frameAt(S.simT);
    if (k !== S.frame) applyFrame(k);
    if (k >= S.frames.length - 1 && S.done) setPlaying(false);
  }
  // Draw only when something changed (a new frame, the camera, a layer, the window) or
  // while playing: an idle page costs nothing.
  if (dirty || S.playing) {
    dirty = false;
    if (now - probeT >= 1000) {
      probeT = now;
      probe();
    } else {
      renderer.render(scene, camera);
    }
    fpsCount++;
  }
  if (now - fpsT0 >= 1000) {
    fps = Math.round(fpsCount * 1000 / (now - fpsT0)); fpsCount = 0; fpsT0 = now;
    // Shown while playing, when the rate matters.
    el('fps').textContent = S.playing ? `${fps} fps` + (scale < 1 ? ` · ${Math.round(scale * 100)}% resolution` : '') : '';
  }
  if (now - publishT >= 250) { publishT = now; publish(); }
  requestAnimationFrame(loop);
}

// ---------------------------------------------------------------- loading
async function fetchSince(n) {
  const r = await fetch('/session.json?since=' + n, { cache: 'no-store' });
  if (!r.ok) throw new Error('/session.json: HTTP ' + r.status);
  return r.json();
}

function take(doc) {
  if (doc.format !== 'waldo-session/1') throw new Error('not a waldo-session/1 document: ' + doc.format);
  S.header = doc;
  rebuildHeader(doc);
  if (doc.first === 0) { S.frames = doc.frames; measuredAt = []; measuredFrames = 0; } else S.frames.push(...doc.frames);
  S.done = doc.done !== false;
  rebuildDerived();
  el('followbox').hidden = S.done;
}

async function poll() {
  try {
    const doc = await fetchSince(S.frames.length);
    take(doc);
    if (S.frames.length && !S.framed) { world.updateMatrixWorld(true); frameCamera(); }
    // Following a live session: the frames that came are played through until the next
    // poll (the loop chases the newest), the newest shown at once when the session ends.
    if (S.follow && S.frames.length && S.done) applyFrame(S.frames.length - 1);
    S.chaseRate = (S.frames.length - 1 - S.frame) / 0.45; // frames a second, to be there by the next poll
    if (S.frames.length) body.dataset.status = 'ready';
    publish();
  } catch (e) {
    el('live').textContent = '● connection lost';
  }
  if (!S.done) setTimeout(poll, 400);
  else el('followbox').hidden = true;
}

async function start() {
  resize();
  let doc;
  try {
    doc = await fetchSince(0);
    take(doc);
  } catch (e) {
    fail('cannot load the session: ' + e.message);
    return;
  }
  world.updateMatrixWorld(true);
  frameCamera();
  S.speed = +(params.get('speed') || 1);
  el('speed').value = String(S.speed);
  S.follow = params.get('follow') !== '0' && !S.done;
  el('follow').checked = S.follow;
  let k = S.follow ? S.frames.length - 1 : 0;
  if (params.has('frame')) k = +params.get('frame');
  else if (params.has('t') && S.frames.length) k = frameAt(S.frames[0].t + +params.get('t'));
  if (params.has('frame') || params.has('t')) { S.follow = false; el('follow').checked = false; }
  applyFrame(k);
  world.updateMatrixWorld(true);
  renderer.render(scene, camera);
  body.dataset.status = S.frames.length ? 'ready' : 'empty';
  publish();
  if (params.get('play') === '1') setPlaying(true);
  requestAnimationFrame(loop);
  if (!S.done) setTimeout(poll, 400);
}

start();
