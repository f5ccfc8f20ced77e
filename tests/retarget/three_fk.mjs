// three.js's BVHLoader and AnimationMixer as the oracle of a retargeted BVH (run by
// test_viewers.sh): `node three_fk.mjs OUT.bvh REF.json N VIEWER_DIR` loads OUT.bvh with the
// `three` of VIEWER_DIR/node_modules (the viewer's own), and checks that it has one bone per
// joint and end site of REF.json (tg_fk_reference fk), N of them joints (the target skeleton's
// joint count), the file's frame count, and that every bone's world position is where our
// forward kinematics puts it at each reference frame (within 1e-3 cm; BVH axes and units,
// which three.js keeps). Exits 1 on any mismatch, naming it.
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const [bvhPath, refPath, targetJoints, viewerDir] = process.argv.slice(2);
if (!viewerDir) {
  console.error('usage: node three_fk.mjs OUT.bvh REF.json TARGET_JOINTS VIEWER_DIR');
  process.exit(2);
}
const three = path.join(viewerDir, 'node_modules', 'three');
if (!existsSync(path.join(three, 'build', 'three.module.js'))) {
  console.error(`three_fk: ${three} is missing: run scripts/setup (npm ci in viewer/)`);
  process.exit(1);
}
const THREE = await import(pathToFileURL(path.join(three, 'build', 'three.module.js')).href);
const { BVHLoader } = await import(pathToFileURL(path.join(three, 'examples', 'jsm', 'loaders', 'BVHLoader.js')).href);

const TOLERANCE = 1e-3;
const ref = JSON.parse(readFileSync(refPath, 'utf8'));
const errors = [];
const r = new BVHLoader().parse(readFileSync(bvhPath, 'utf8'));
const bones = r.skeleton.bones;
if (bones.length !== ref.joints.length) errors.push(`${bones.length} bones, expected ${ref.joints.length} (joints and end sites)`);
const joints = ref.joints.filter(j => !j.end_site).length;
if (joints !== +targetJoints) errors.push(`the file has ${joints} joints, the target skeleton ${targetJoints}`);
const frames = r.clip.tracks[0].times.length;
if (frames !== ref.frames) errors.push(`clip has ${frames} frames, the file ${ref.frames}`);
ref.joints.forEach((j, k) => {
  if (!j.end_site && bones[k] && bones[k].name !== j.name) errors.push(`bone ${k} is ${bones[k].name}, expected ${j.name}`);
});

const root = bones[0];
const mixer = new THREE.AnimationMixer(root);
// Once, held at the end: a repeating action would wrap the last frame's time to frame 0.
mixer.clipAction(r.clip).setLoop(THREE.LoopOnce, 1).play().clampWhenFinished = true;
let worst = 0;
for (const [frame, rows] of Object.entries(ref.positions)) {
  mixer.setTime(+frame * r.clip.duration / (frames - 1));
  root.updateMatrixWorld(true);
  rows.forEach((want, k) => {
    if (!bones[k]) return;
    const v = new THREE.Vector3();
    bones[k].getWorldPosition(v);
    const err = Math.hypot(v.x - want[0], v.y - want[1], v.z - want[2]);
    worst = Math.max(worst, err);
    if (err > TOLERANCE) errors.push(`frame ${frame}: ${bones[k].name} at ${v.toArray()}, expected ${want} (${err})`);
  });
}
console.log(`three_fk: ${bones.length} bones, ${frames} frames, ${Object.keys(ref.positions).length} frames compared, ` +
            `worst position error ${worst.toExponential(3)}`);
for (const e of errors.slice(0, 20)) console.log('three_fk: MISMATCH', e);
process.exit(errors.length ? 1 : 0);
