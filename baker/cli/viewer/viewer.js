// The page of `kiln view`: lists the previews of the served folder and shows
// one at a time. document.body.dataset.state is 'empty', 'loading', 'loaded'
// or 'error', and window.kilnView.state() describes what three.js draws, for
// tests and for poking at from the console.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { RoomEnvironment } from 'three/addons/environments/RoomEnvironment.js';

const $ = (id) => document.getElementById(id);
const body = document.body;
const view = $('view');

const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.append(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x505050);
// Metals show only what they reflect: without surroundings they are black.
// Software GL (SwiftShader, as in headless tests) takes seconds to compile
// the environment's filters, and goes without.
if (!softwareGl()) {
  const pmrem = new THREE.PMREMGenerator(renderer);
  scene.environment = pmrem.fromScene(new RoomEnvironment(), 0.04).texture;
  pmrem.dispose();
}
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
// A light that moves with the camera keeps the side one looks at lit.
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(0.5, 1, 0.5);
camera.add(sun);
scene.add(camera);

const controls = new OrbitControls(camera, renderer.domElement);
controls.addEventListener('change', render);

const draco = new DRACOLoader();
draco.setDecoderPath('/three/examples/jsm/libs/draco/');
const loader = new GLTFLoader();
loader.setDRACOLoader(draco);
loader.setMeshoptDecoder(MeshoptDecoder);

// The open preview: its root object and its primitives grouped by material.
let current = null;
// Only the last preview asked for is shown when clicks outrun loading.
let requested = 0;

function softwareGl() {
  const gl = renderer.getContext();
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  return /swiftshader|llvmpipe|software/i.test(String(name));
}

function render() {
  renderer.render(scene, camera);
}

function resize() {
  const w = Math.max(view.clientWidth, 1);
  const h = Math.max(view.clientHeight, 1);
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  render();
}
new ResizeObserver(resize).observe(view);

function formatBytes(n) {
  if (n < 1024) return `${n} B`;
  if (n < 1024 * 1024) return `${(n / 1024).toFixed(1)} KiB`;
  return `${(n / 1024 / 1024).toFixed(1)} MiB`;
}

// Counts of the file itself, summed over its meshes' primitives: what the
// bake wrote, whatever the scene instantiates.
function countsOf(json) {
  let triangles = 0;
  let vertices = 0;
  let lines = 0;
  for (const mesh of json.meshes ?? []) {
    for (const p of mesh.primitives ?? []) {
      const position = json.accessors?.[p.attributes?.POSITION];
      if (!position) continue;
      vertices += position.count;
      const n = p.indices !== undefined ? json.accessors[p.indices].count : position.count;
      switch (p.mode ?? 4) {
        case 4: triangles += Math.floor(n / 3); break;
        case 5: case 6: triangles += Math.max(0, n - 2); break;
        case 1: lines += Math.floor(n / 2); break;
        case 3: lines += Math.max(0, n - 1); break;
        case 2: lines += n; break;
      }
    }
  }
  return { triangles, vertices, lines };
}

// Every drawn object under its glTF material, 'default' for primitives
// without one. Keys are material indices: names need not be unique.
function materialGroups(gltf) {
  const json = gltf.parser.json;
  const groups = new Map();
  gltf.scene.traverse((o) => {
    if (!o.isMesh && !o.isLine && !o.isPoints) return;
    const a = gltf.parser.associations.get(o);
    const primitive = a?.meshes !== undefined && a?.primitives !== undefined
      ? json.meshes[a.meshes].primitives[a.primitives] : undefined;
    const index = primitive?.material;
    const key = index === undefined ? 'default' : String(index);
    if (!groups.has(key)) {
      const label = index === undefined ? 'default' : json.materials?.[index]?.name || `material ${index}`;
      groups.set(key, { key, index: index ?? Infinity, label, objects: [] });
    }
    groups.get(key).objects.push(o);
  });
  return [...groups.values()].sort((a, b) => a.index - b.index);
}

function frame(root) {
  const box = new THREE.Box3().setFromObject(root, true);
  if (box.isEmpty()) return;
  const center = box.getCenter(new THREE.Vector3());
  const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1e-6);
  const vfov = THREE.MathUtils.degToRad(camera.fov);
  const hfov = 2 * Math.atan(Math.tan(vfov / 2) * camera.aspect);
  const dist = (radius / Math.sin(Math.min(vfov, hfov) / 2)) * 1.05;
  camera.near = dist / 1000;
  camera.far = dist + radius * 10;
  camera.position.copy(center).add(new THREE.Vector3(1, 0.7, 1.2).normalize().multiplyScalar(dist));
  camera.updateProjectionMatrix();
  controls.target.copy(center);
  controls.update();
}

function dispose(root) {
  root.traverse((o) => {
    o.geometry?.dispose();
    for (const m of [o.material ?? []].flat()) {
      for (const v of Object.values(m)) if (v?.isTexture) v.dispose();
      m.dispose();
    }
  });
}

function applyWireframe() {
  const on = $('wireframe').checked;
  current?.root.traverse((o) => {
    if (!o.isMesh) return;
    for (const m of [o.material].flat()) m.wireframe = on;
  });
  body.dataset.wireframe = on ? 'on' : 'off';
  render();
}

function showMaterials(groups) {
  const list = $('materials');
  list.replaceChildren();
  for (const g of groups) {
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = true;
    box.dataset.material = g.key;
    box.addEventListener('change', () => {
      for (const o of g.objects) o.visible = box.checked;
      render();
    });
    const label = document.createElement('label');
    label.append(box, ` ${g.label}`);
    const item = document.createElement('li');
    item.append(label);
    list.append(item);
  }
}

function showCounts(c) {
  $('triangles').textContent = String(c.triangles);
  $('vertices').textContent = String(c.vertices);
  $('lines').textContent = String(c.lines);
  for (const e of document.querySelectorAll('#counts .lines')) e.hidden = c.lines === 0;
}

function showError(message) {
  $('error').textContent = message;
  $('error').hidden = !message;
}

async function open(name) {
  const ticket = ++requested;
  body.dataset.state = 'loading';
  body.dataset.file = name;
  showError('');
  for (const b of document.querySelectorAll('#previews button')) {
    b.setAttribute('aria-current', String(b.dataset.name === name));
  }
  let gltf;
  try {
    gltf = await loader.loadAsync(`/files/${encodeURIComponent(name)}`);
  } catch (err) {
    if (ticket !== requested) return;
    body.dataset.state = 'error';
    showError(`${name}: ${err.message ?? err}`);
    return;
  }
  if (ticket !== requested) {
    dispose(gltf.scene);
    return;
  }
  if (current) {
    scene.remove(current.root);
    dispose(current.root);
  }
  const groups = materialGroups(gltf);
  current = { name, root: gltf.scene, groups };
  scene.add(gltf.scene);
  $('file').textContent = name;
  $('model').hidden = false;
  showCounts(countsOf(gltf.parser.json));
  showMaterials(groups);
  applyWireframe();
  frame(gltf.scene);
  render();
  history.replaceState(null, '', `#${encodeURIComponent(name)}`);
  body.dataset.state = 'loaded';
}

async function listPreviews() {
  const res = await fetch('/api/previews', { cache: 'no-store' });
  if (!res.ok) throw new Error(`/api/previews: ${res.status}`);
  const previews = await res.json();
  const list = $('previews');
  list.replaceChildren();
  for (const p of previews) {
    const button = document.createElement('button');
    button.type = 'button';
    button.dataset.name = p.name;
    const name = document.createElement('span');
    name.textContent = p.name;
    const bytes = document.createElement('span');
    bytes.className = 'bytes';
    bytes.textContent = formatBytes(p.bytes);
    button.append(name, bytes);
    button.addEventListener('click', () => open(p.name));
    const item = document.createElement('li');
    item.append(button);
    list.append(item);
  }
  $('no-previews').hidden = previews.length > 0;
  return previews;
}

$('wireframe').addEventListener('change', applyWireframe);

window.kilnView = {
  // What three.js draws now: the file, whether meshes are wireframe, and the
  // material groups with the number of their objects that are visible.
  state() {
    if (!current) return null;
    let meshes = 0;
    let wireframe = 0;
    current.root.traverse((o) => {
      if (!o.isMesh) return;
      meshes++;
      if ([o.material].flat().every((m) => m.wireframe)) wireframe++;
    });
    return {
      file: current.name,
      meshes,
      wireframeMeshes: wireframe,
      materials: current.groups.map((g) => ({
        key: g.key,
        label: g.label,
        objects: g.objects.length,
        visible: g.objects.filter((o) => o.visible).length,
      })),
    };
  },
};

resize();
try {
  const previews = await listPreviews();
  const wanted = decodeURIComponent(location.hash.slice(1));
  if (previews.some((p) => p.name === wanted)) await open(wanted);
} catch (err) {
  body.dataset.state = 'error';
  showError(err.message ?? String(err));
}
