// The cylstereo viewer: the stereo pair of a `cylstereo stereo` output folder on one sphere per
// eye (WebXR: the left image to the left eye), and on a desktop mono / anaglyph / side-by-side
// views and a 6-DoF mode that walks a little inside mesh.glb.
//
// Frames: three.js / glTF (Y up, -Z forward). An equirectangular image's centre column looks
// forward (-Z), columns to its right look right (+X), row 0 looks up: the sphere shader maps a
// view direction d to u = 0.5 + atan(d.x, -d.z) / 2pi, v = 0.5 + asin(d.y) / pi exactly per
// fragment, so the picture does not depend on the sphere's tessellation.
//
// URL parameters (for links and the tests): mode=mono|anaglyph|sbs|6dof, yaw and pitch
// (degrees; yaw turns right, pitch up), fov (vertical, degrees).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { VRButton } from 'three/addons/webxr/VRButton.js';

const LAYER = { left: 1, right: 2, anaglyph: 3, mesh: 4 };
const SPHERE_RADIUS = 1000; // metres: a head offset of 1.6 m moves the picture < 0.1 deg
const MAX_WALK = 0.5; // metres from the capture point in 6-DoF mode
const WALK_SPEED = 0.6; // metres per second

const params = new URLSearchParams(location.search);
const state = {
  mode: params.get('mode') || 'mono',
  yaw: Number(params.get('yaw') || 0),
  pitch: Number(params.get('pitch') || 0),
  fov: Number(params.get('fov') || 75),
  position: new THREE.Vector3(),
  available: {},
  ready: false,
  error: null,
};
const view = document.getElementById('view');
const message = document.getElementById('message');

function showMessage(text) {
  message.textContent = text;
  message.classList.add('shown');
}

const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setClearColor(0x101018, 1);
renderer.xr.enabled = true;
renderer.xr.setReferenceSpaceType('local');
view.appendChild(renderer.domElement);

const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(state.fov, 1, 0.01, 5000);
camera.rotation.order = 'YXZ';

const VERTEX = `
varying vec3 vDir;
void main() {
  vDir = position;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;
const FRAGMENT = `
uniform sampler2D map;
uniform vec4 rect; // the eye's part of the image: u0, v0, du, dv
varying vec3 vDir;
const float PI_ = 3.141592653589793;
void main() {
  vec3 d = normalize(vDir);
  vec2 uv = vec2(0.5 + atan(d.x, -d.z) / (2.0 * PI_), 0.5 + asin(clamp(d.y, -1.0, 1.0)) / PI_);
  gl_FragColor = vec4(texture2D(map, rect.xy + rect.zw * uv).rgb, 1.0);
}`;

// One sphere showing `rect` of `texture`, seen only by cameras with `layer` enabled.
function sphere(texture, rect, layer) {
  const material = new THREE.ShaderMaterial({
    uniforms: { map: { value: texture }, rect: { value: new THREE.Vector4(...rect) } },
    vertexShader: VERTEX,
    fragmentShader: FRAGMENT,
    side: THREE.BackSide,
    depthWrite: false,
  });
  const mesh = new THREE.Mesh(new THREE.SphereGeometry(SPHERE_RADIUS, 96, 48), material);
  mesh.layers.set(layer);
  mesh.frustumCulled = false;
  scene.add(mesh);
  return mesh;
}

// The raw 8-bit values of the file are shown as they are (no colour-space conversion), and
// there are no mipmaps, so the seam of atan() shows no line.
async function loadTexture(url, wrapS) {
  const texture = await new THREE.TextureLoader().loadAsync(url);
  texture.colorSpace = THREE.NoColorSpace;
  texture.generateMipmaps = false;
  texture.minFilter = THREE.LinearFilter;
  texture.magFilter = THREE.LinearFilter;
  texture.wrapS = wrapS;
  texture.wrapT = THREE.ClampToEdgeWrapping;
  return texture;
}

// Which files of the folder make the stereo pair: left.png + right.png, else an over-under
// (NAME_360_TB) or side-by-side (NAME_360_LR) image split in halves.
function pickEyes(files) {
  const has = new Set(files);
  if (has.has('left.png') && has.has('right.png')) {
    return { left: ['left.png', [0, 0, 1, 1]], right: ['right.png', [0, 0, 1, 1]] };
  }
  const tb = files.find((f) => /_360_TB\.(jpe?g|png)$/i.test(f));
  if (tb) return { left: [tb, [0, 0.5, 1, 0.5]], right: [tb, [0, 0, 1, 0.5]] };
  const lr = files.find((f) => /_360_LR\.(jpe?g|png)$/i.test(f));
  if (lr) return { left: [lr, [0, 0, 0.5, 1]], right: [lr, [0.5, 0, 0.5, 1]] };
  return null;
}

async function load() {
  const res = await fetch('/api/outputs');
  if (!res.ok) throw new Error(`/api/outputs: ${res.status}`);
  const { folder, files } = await res.json();
  const eyes = pickEyes(files);
  if (!eyes) {
    showMessage(
      `No stereo outputs in the folder “${folder}”: expected left.png and right.png, or ` +
        `NAME_360_TB.jpg. Make them with: cylstereo stereo PHOTO -o ${folder}`,
    );
    return false;
  }
  const textures = new Map();
  const texture = async (name, rect) => {
    const wrap = rect[2] === 1 ? THREE.RepeatWrapping : THREE.ClampToEdgeWrapping;
    const key = `${name}|${wrap}`;
    if (!textures.has(key)) textures.set(key, loadTexture(`/out/${encodeURIComponent(name)}`, wrap));
    return textures.get(key);
  };
  sphere(await texture(...eyes.left), eyes.left[1], LAYER.left);
  sphere(await texture(...eyes.right), eyes.right[1], LAYER.right);
  state.available = { mono: true, sbs: true, anaglyph: files.includes('anaglyph.png'), '6dof': files.includes('mesh.glb') };
  if (state.available.anaglyph) {
    sphere(await texture('anaglyph.png', [0, 0, 1, 1]), [0, 0, 1, 1], LAYER.anaglyph);
  }
  if (state.available['6dof']) {
    const gltf = await new GLTFLoader().loadAsync('/out/mesh.glb');
    gltf.scene.traverse((o) => o.layers.set(LAYER.mesh));
    scene.add(gltf.scene);
  }
  return true;
}

// --- desktop controls -------------------------------------------------------------------------

function setMode(mode) {
  if (!state.available[mode]) return false;
  state.mode = mode;
  for (const b of document.querySelectorAll('#bar button')) b.classList.toggle('on', b.dataset.mode === mode);
  document.getElementById('hint').textContent =
    mode === '6dof' ? 'drag to look, WASD / two-finger drag to move (0.5 m at most)' : 'drag to look around';
  if (mode !== '6dof') state.position.set(0, 0, 0);
  return true;
}

for (const b of document.querySelectorAll('#bar button')) b.addEventListener('click', () => setMode(b.dataset.mode));

const pointers = new Map();
renderer.domElement.addEventListener('pointerdown', (e) => {
  pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
  renderer.domElement.setPointerCapture(e.pointerId);
});
renderer.domElement.addEventListener('pointermove', (e) => {
  const last = pointers.get(e.pointerId);
  if (!last) return;
  const perPixel = state.fov / renderer.domElement.clientHeight;
  const dx = e.clientX - last.x, dy = e.clientY - last.y;
  pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
  if (pointers.size >= 2 && state.mode === '6dof') {
    walk(dx * 0.002, 0, dy * 0.002);
  } else if (pointers.size === 1) {
    state.yaw -= dx * perPixel;
    state.pitch = Math.max(-89, Math.min(89, state.pitch + dy * perPixel));
  }
});
const release = (e) => pointers.delete(e.pointerId);
renderer.domElement.addEventListener('pointerup', release);
renderer.domElement.addEventListener('pointercancel', release);

const keys = new Set();
addEventListener('keydown', (e) => keys.add(e.code));
addEventListener('keyup', (e) => keys.delete(e.code));
addEventListener('blur', () => keys.clear());

// Moves by (right, up, back) metres in the view's own frame, staying within MAX_WALK.
function walk(right, up, back) {
  const yaw = THREE.MathUtils.degToRad(state.yaw);
  const step = new THREE.Vector3(right, up, back).applyAxisAngle(new THREE.Vector3(0, 1, 0), -yaw);
  state.position.add(step);
  if (state.position.length() > MAX_WALK) state.position.setLength(MAX_WALK);
}

function moveByKeys(dt) {
  if (state.mode !== '6dof') return;
  const d = WALK_SPEED * dt;
  const k = (c) => (keys.has(c) ? 1 : 0);
  const right = k('KeyD') - k('KeyA'), back = k('KeyS') - k('KeyW'), up = k('KeyR') - k('KeyF');
  if (right || back || up) walk(right * d, up * d, back * d);
}

// --- rendering --------------------------------------------------------------------------------

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  if (renderer.xr.isPresenting || w === 0 || h === 0) return;
  renderer.setSize(w, h, false);
}
addEventListener('resize', resize);

function draw(x, y, w, h, layer) {
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  camera.layers.set(layer);
  renderer.setViewport(x, y, w, h);
  renderer.setScissor(x, y, w, h);
  renderer.render(scene, camera);
}

let last = performance.now();
let frames = 0;
function frame(now) {
  const dt = Math.min(0.1, (now - last) / 1000);
  last = now;
  if (!state.ready) return;
  if (renderer.xr.isPresenting) {
    // The XR cameras add layer 1 (left eye) and 2 (right eye) to this camera's mask.
    camera.layers.set(0);
    camera.position.set(0, 0, 0);
    renderer.render(scene, camera);
    frames++;
    return;
  }
  resize();
  moveByKeys(dt);
  camera.fov = state.fov;
  camera.rotation.set(THREE.MathUtils.degToRad(state.pitch), THREE.MathUtils.degToRad(-state.yaw), 0);
  camera.position.copy(state.position);
  const size = renderer.getDrawingBufferSize(new THREE.Vector2());
  const [w, h] = [size.x, size.y];
  renderer.setScissorTest(true);
  renderer.clear();
  if (state.mode === 'sbs') {
    const half = Math.floor(w / 2);
    draw(0, 0, half, h, LAYER.left);
    draw(half, 0, w - half, h, LAYER.right);
  } else {
    const layer = { mono: LAYER.left, anaglyph: LAYER.anaglyph, '6dof': LAYER.mesh }[state.mode];
    draw(0, 0, w, h, layer);
  }
  renderer.setScissorTest(false);
  frames++;
}
renderer.setAnimationLoop(frame);

// What the tests (and curious users, from the console) can read: the view, and while presenting
// each XR eye's camera (projection and camera-to-world matrices, viewport in pixels).
window.cylstereoViewer = {
  state: () => ({
    mode: state.mode,
    yaw: state.yaw,
    pitch: state.pitch,
    fov: state.fov,
    position: state.position.toArray(),
    available: state.available,
    ready: state.ready,
    error: state.error,
    frames,
    presenting: renderer.xr.isPresenting,
    eyes: renderer.xr.isPresenting
      ? renderer.xr.getCamera().cameras.map((c) => ({
          projection: c.projectionMatrix.toArray(),
          world: c.matrixWorld.toArray(),
          viewport: c.viewport.toArray(),
        }))
      : [],
    canvas: [renderer.domElement.width, renderer.domElement.height],
  }),
  setMode,
  // The canvas's pixels as a PNG data URL (the drawing buffer is preserved between frames).
  snapshot: () => renderer.domElement.toDataURL('image/png'),
};

load()
  .then((ok) => {
    if (!ok) return;
    for (const b of document.querySelectorAll('#bar button')) b.disabled = !state.available[b.dataset.mode];
    if (!setMode(state.mode)) setMode('mono');
    document.body.appendChild(VRButton.createButton(renderer));
    state.ready = true;
  })
  .catch((e) => {
    state.error = String(e);
    showMessage(`Cannot load the outputs: ${e}`);
  });
