// Loads a BVH file we wrote with three.js's BVHLoader (plain Node, no DOM) and
// compares the world joint positions three.js computes with our own FK.
//
//   node threejs_positions.mjs OURS.json [TOLERANCE_MM]
//
// OURS.json is the output of bvh_positions (tests/clients/bvh_positions.c): the
// written file's path, the sampled frames, and our world positions in metres for
// every joint (end sites included) in file order, which is also the order of
// three.js's skeleton.bones. For each sampled frame we pose every bone from the
// clip's keyframe values at that frame (BVHLoader makes one position track, which
// is OFFSET + position channels, and one quaternion track per non-end-site bone),
// update world matrices and read each bone's world position. three.js does no unit
// conversion: its positions are in file units, scaled here by unit_scale_m.
// Prints one JSON line {file, bones, frames, max_mm, worst}; exit 1 when a bone
// is missing or any position differs by more than the tolerance (default 0.1 mm).
import { readFileSync } from 'node:fs';
import { Vector3 } from 'three';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';

const [oursPath, tolArg] = process.argv.slice(2);
if (!oursPath) {
    console.error('usage: node threejs_positions.mjs OURS.json [TOLERANCE_MM]');
    process.exit(2);
}
const tolMm = tolArg === undefined ? 0.1 : Number(tolArg);
const ours = JSON.parse(readFileSync(oursPath, 'utf8'));

const { skeleton, clip } = new BVHLoader().parse(readFileSync(ours.written, 'utf8'));
const bones = skeleton.bones;
const fail = (msg) => {
    console.error(`threejs: ${ours.written}: ${msg}`);
    process.exit(1);
};
if (bones.length !== ours.joints.length)
    fail(`three.js has ${bones.length} bones, our reader ${ours.joints.length} joints`);

// Tracks come in bone order, two per non-end-site bone: position, quaternion.
const posTrack = new Map(), rotTrack = new Map();
let t = 0;
bones.forEach((bone, i) => {
    if (ours.joints[i].end_site) return;
    const p = clip.tracks[t++], q = clip.tracks[t++];
    if (!p || p.name !== `${bone.name}.position` || !q || q.name !== `${bone.name}.quaternion`)
        fail(`unexpected tracks for bone ${i} "${bone.name}": ${p && p.name}, ${q && q.name}`);
    posTrack.set(i, p);
    rotTrack.set(i, q);
});

let maxMm = 0, worst = null;
const world = new Vector3();
for (const [k, frame] of ours.frames.entries()) {
    bones.forEach((bone, i) => {
        const p = posTrack.get(i), q = rotTrack.get(i);
        if (!p) return; // end site: rest offset only
        if (p.times.length !== ours.nframes) fail(`bone "${bone.name}": ${p.times.length} keys`);
        bone.position.fromArray(p.values, 3 * frame);
        bone.quaternion.fromArray(q.values, 4 * frame);
    });
    bones[0].updateMatrixWorld(true);
    bones.forEach((bone, i) => {
        world.setFromMatrixPosition(bone.matrixWorld).multiplyScalar(ours.unit_scale_m);
        const [x, y, z] = ours.positions[k][i];
        const mm = 1000 * Math.hypot(world.x - x, world.y - y, world.z - z);
        if (!Number.isNaN(maxMm) && !(mm <= maxMm)) { // NaN sticks
            maxMm = mm;
            worst = { joint: ours.joints[i].name, frame, mm };
        }
    });
}
console.log(JSON.stringify({
    file: ours.written, bones: bones.length, frames: ours.frames.length, max_mm: maxMm, worst,
}));
if (!(maxMm <= tolMm)) fail(`max difference ${maxMm.toFixed(6)} mm exceeds ${tolMm} mm`);
