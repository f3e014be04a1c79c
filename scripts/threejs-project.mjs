// Loads a GLB with three.js' GLTFLoader and projects every vertex of its first mesh with a
// default three.js camera at the scene's camera node (or the origin): a PerspectiveCamera
// looking down -Z with +Y up, 90° vertical FOV, aspect 1. Prints JSON: the NDC of each vertex
// ([x, y, z]; x right, y up) and the triangle indices, so tests can check which way up and
// which handedness three.js sees. Usage: node threejs-project.mjs FILE.glb
import { readFileSync } from 'node:fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const bytes = readFileSync(process.argv[2]);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
new GLTFLoader().parse(buffer, '', (gltf) => {
  gltf.scene.updateMatrixWorld(true);
  const camera = new THREE.PerspectiveCamera(90, 1, 0.01, 1000);
  const node = gltf.cameras[0];
  if (node) {
    node.getWorldPosition(camera.position);
    node.getWorldQuaternion(camera.quaternion);
  }
  camera.updateMatrixWorld(true);
  let mesh = null;
  gltf.scene.traverse((o) => { if (!mesh && o.isMesh) mesh = o; });
  const pos = mesh.geometry.getAttribute('position');
  const ndc = [];
  const v = new THREE.Vector3();
  for (let i = 0; i < pos.count; i++) {
    v.fromBufferAttribute(pos, i).applyMatrix4(mesh.matrixWorld).project(camera);
    ndc.push([v.x, v.y, v.z]);
  }
  const index = mesh.geometry.getIndex();
  console.log(JSON.stringify({ ndc, indices: index ? Array.from(index.array) : [], side: mesh.material.side }));
}, (err) => { console.error(String(err)); process.exit(1); });
