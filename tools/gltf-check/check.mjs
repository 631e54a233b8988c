// Reads a glTF file with two readers that are not Lantern and prints one JSON object:
// the Khronos glTF-Validator's report (errors, and the codes of warnings and infos) and what
// glTF Transform reads (nodes, meshes, cameras, lights), for tests/it/export.rs to compare with
// what Lantern meant to write. Usage: node check.mjs FILE
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';

const file = process.argv[2];
if (!file) {
  console.error('usage: node check.mjs FILE.glb|FILE.gltf');
  process.exit(2);
}
const dir = path.dirname(file);
const bytes = new Uint8Array(await readFile(file));
const report = await validator.validateBytes(bytes, {
  uri: path.basename(file),
  maxIssues: 1000,
  externalResourceFunction: (uri) => readFile(path.join(dir, decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
});
const issues = report.issues;
const codes = (severity) => [...new Set(issues.messages.filter((m) => m.severity === severity).map((m) => m.code))].sort();

const io = new NodeIO().registerExtensions(ALL_EXTENSIONS);
const document = await io.read(file);
const root = document.getRoot();
const lightOf = (node) => node.getExtension('KHR_lights_punctual');
const out = {
  validator: {
    errors: issues.numErrors,
    error_messages: issues.messages.filter((m) => m.severity === 0).map((m) => `${m.code} ${m.pointer ?? ''}: ${m.message}`),
    warnings: codes(1),
    infos: codes(2),
  },
  nodes: root.listNodes().map((node) => ({
    name: node.getName(),
    translation: node.getTranslation(),
    rotation: node.getRotation(),
    scale: node.getScale(),
    mesh: node.getMesh()?.getName() ?? null,
    camera: node.getCamera()?.getName() ?? null,
    light: lightOf(node)?.getName() ?? null,
    extras: node.getExtras(),
  })),
  meshes: root.listMeshes().map((mesh) => ({
    name: mesh.getName(),
    vertices: mesh.listPrimitives().map((p) => p.getAttribute('POSITION').getCount()),
    indices: mesh.listPrimitives().map((p) => p.getIndices()?.getCount() ?? 0),
  })),
  cameras: root.listCameras().map((camera) => ({
    name: camera.getName(),
    type: camera.getType(),
    yfov: camera.getYFov(),
    znear: camera.getZNear(),
    ymag: camera.getYMag(),
  })),
  lights: root.listExtensionsUsed().some((e) => e.extensionName === 'KHR_lights_punctual')
    ? root.listNodes().filter(lightOf).map((node) => {
        const light = lightOf(node);
        return {
          node: node.getName(),
          name: light.getName(),
          type: light.getType(),
          color: light.getColor(),
          intensity: light.getIntensity(),
          inner: light.getInnerConeAngle(),
          outer: light.getOuterConeAngle(),
        };
      })
    : [],
};
console.log(JSON.stringify(out));
