// Loads a .glb with three.js's GLTFLoader in Node (no DOM: files without textures) and prints
// what it made: lights with their colour, intensity, decay and angles, meshes with their vertex
// counts, and each object's userData (where glTF extras go). Usage: node three.mjs FILE.glb
import { readFile } from 'node:fs/promises';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

const file = process.argv[2];
const bytes = await readFile(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
const lights = [];
const meshes = [];
const nodes = [];
gltf.scene.traverse((object) => {
  if (object.isLight) {
    lights.push({
      name: object.name,
      type: object.type,
      color: [object.color.r, object.color.g, object.color.b],
      intensity: object.intensity,
      decay: object.decay ?? null,
      angle: object.angle ?? null,
      penumbra: object.penumbra ?? null,
    });
  } else if (object.isMesh) {
    meshes.push({ name: object.name, vertices: object.geometry.getAttribute('position').count });
  }
  if (object.userData && object.userData.lantern) {
    nodes.push({ name: object.name, lantern: object.userData.lantern });
  }
});
console.log(JSON.stringify({ lights, meshes, nodes_with_lantern: nodes.length, cameras: gltf.cameras.length }));
