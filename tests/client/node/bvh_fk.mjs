// Reads a BVH file with three.js's BVHLoader (an implementation independent
// of the project's writer) and prints, as JSON on stdout, every joint's world
// position in every frame from three.js's own scene-graph forward kinematics:
//   {"frame_time": s, "names": [...], "parents": [...], "frames": [[[x, y, z],
//   ...], ...]}
// Usage: node bvh_fk.mjs FILE.bvh   (run by tests/motion/export/bvh_writer_test)
import { readFileSync } from 'node:fs';
import { Vector3 } from 'three';
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';

const text = readFileSync(process.argv[2], 'utf8');
const { skeleton, clip } = new BVHLoader().parse(text);
const bones = skeleton.bones.filter((b) => b.name !== 'ENDSITE');
const tracks = new Map(clip.tracks.map((t) => [t.name, t]));
const root = skeleton.bones[0];
const rootTrack = tracks.get(root.name + '.position');
const numFrames = rootTrack.times.length;
const frames = [];
const world = new Vector3();
for (let f = 0; f < numFrames; ++f) {
  // The keyframes themselves, not an interpolation between them.
  for (const bone of bones) {
    bone.position.fromArray(tracks.get(bone.name + '.position').values, f * 3);
    bone.quaternion.fromArray(
        tracks.get(bone.name + '.quaternion').values, f * 4);
  }
  root.updateMatrixWorld(true);
  frames.push(bones.map((b) => b.getWorldPosition(world).toArray()));
}
process.stdout.write(JSON.stringify({
  frame_time: numFrames > 1 ? rootTrack.times[1] - rootTrack.times[0] : null,
  names: bones.map((b) => b.name),
  parents: bones.map((b) => (b.parent && b.parent.isBone ? b.parent.name : null)),
  frames,
}));
