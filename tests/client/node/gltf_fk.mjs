// Reads a glTF file (.gltf with an embedded buffer, or .glb) with three.js's
// GLTFLoader (an implementation independent of the project's writer), plays
// its animation with an AnimationMixer at every keyframe time, and prints, as
// JSON on stdout, every skinned person's joint world positions from
// three.js's own scene graph:
//   {"extras": {...scene extras}, "times": [s, ...], "people": [{"name":
//   "person_1_body", "joints": [names], "frames": [[[x, y, z], ...], ...]}]}
// Usage: node gltf_fk.mjs FILE   (run by tests/motion/export/gltf_writer_test)
// Node has no DOM; GLTFLoader.parse needs none for files without images
// (but for the ProgressEvent shim below).
import { readFileSync } from 'node:fs';
import { AnimationMixer, LoopOnce, Vector3 } from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

// The one shim: three's FileLoader, which reads the .gltf's data: URI,
// reports progress with a DOM ProgressEvent that node does not have.
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) {
    super(type);
    this.lengthComputable = init.lengthComputable ?? false;
    this.loaded = init.loaded ?? 0;
    this.total = init.total ?? 0;
  }
};

const bytes = readFileSync(process.argv[2]);
const data = bytes.buffer.slice(bytes.byteOffset,
                                bytes.byteOffset + bytes.byteLength);
const gltf = await new GLTFLoader().parseAsync(data, '');
if (gltf.animations.length !== 1) {
  throw new Error(`want one animation, got ${gltf.animations.length}`);
}
const clip = gltf.animations[0];
const times = Array.from(clip.tracks[0].times);
const people = [];
gltf.scene.traverse((object) => {
  if (object.isSkinnedMesh) people.push(object);
});
people.sort((a, b) => (a.name < b.name ? -1 : a.name > b.name ? 1 : 0));
const mixer = new AnimationMixer(gltf.scene);
const action = mixer.clipAction(clip);
action.setLoop(LoopOnce, 1);
action.clampWhenFinished = true;
action.play();
const frames = people.map(() => []);
const world = new Vector3();
for (const time of times) {
  mixer.setTime(time);
  gltf.scene.updateMatrixWorld(true);
  people.forEach((mesh, p) => {
    frames[p].push(mesh.skeleton.bones.map(
        (bone) => bone.getWorldPosition(world).toArray()));
  });
}
process.stdout.write(JSON.stringify({
  extras: gltf.scene.userData,
  times,
  people: people.map((mesh, p) => ({
    name: mesh.name,
    joints: mesh.skeleton.bones.map((bone) => bone.name),
    frames: frames[p],
  })),
}));
