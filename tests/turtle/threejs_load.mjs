// Loads a .glb written by `sylva mesh` with three.js's GLTFLoader under Node and checks what a
// viewer would show: the skinned mesh and its skeleton. Run through scripts/threejs-check.sh,
// which installs three and sets SYLVA_THREEJS_DIR.
//   node threejs_load.mjs FILE.glb [--bones N] [--roots R] [--skinned-meshes M]
// Checks: the scene has M SkinnedMesh objects (default 1; three makes one per glTF primitive,
// and sylva writes one primitive per material), all on one skeleton; the skeleton has N bones
// (as `sylva mesh --stats` reports) of which R are roots (bones whose parent is not a bone);
// the geometry has position, normal, uv, skinIndex and skinWeight; boneInverses are finite and
// invert the bones' rest world matrices; skin indices are in range and weights sum to 1; at
// rest the skinned positions equal the bind positions; a SkeletonHelper can be built.
// Exit status 0 when every check passes, 1 otherwise (three's own error is printed).
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const threeDir = path.join(process.env.SYLVA_THREEJS_DIR ?? '.', 'node_modules', 'three');
const THREE = await import(pathToFileURL(path.join(threeDir, 'build', 'three.module.js')).href);
const { GLTFLoader } = await import(
    pathToFileURL(path.join(threeDir, 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href);

function usage(message) {
    console.error(`threejs_load: ${message}`);
    console.error('usage: node threejs_load.mjs FILE.glb [--bones N] [--roots R] ' +
                  '[--skinned-meshes M]');
    process.exit(2);
}

const args = process.argv.slice(2);
let file = null;
const expected = { bones: null, roots: null, skinnedMeshes: 1 };
for (let i = 0; i < args.length; ++i) {
    const a = args[i];
    const option = { '--bones': 'bones', '--roots': 'roots', '--skinned-meshes': 'skinnedMeshes' }[a];
    if (option) {
        const v = Number(args[++i]);
        if (!Number.isInteger(v) || v < 0) usage(`${a} needs a count`);
        expected[option] = v;
    } else if (file === null) {
        file = a;
    } else {
        usage(`unexpected argument ${a}`);
    }
}
if (file === null) usage('no file');

const failures = [];
function check(ok, message) {
    if (!ok) failures.push(message);
    return ok;
}

const bytes = await readFile(file);
const arrayBuffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
let gltf;
try {
    gltf = await new Promise((resolve, reject) =>
        new GLTFLoader().parse(arrayBuffer, '', resolve, reject));
} catch (e) {
    console.log(`${file}: three.js GLTFLoader rejected the file: ${e?.stack ?? e}`);
    process.exit(1);
}

const scene = gltf.scene;
scene.updateMatrixWorld(true);
const skinned = [];
scene.traverse((o) => { if (o.isSkinnedMesh) skinned.push(o); });
check(skinned.length === expected.skinnedMeshes,
      `${skinned.length} SkinnedMesh objects in the scene, expected ${expected.skinnedMeshes}`);

if (skinned.length > 0) {
    const skeleton = skinned[0].skeleton;
    check(skinned.every((m) => m.skeleton === skeleton),
          'the skinned meshes do not share one skeleton');
    const bones = skeleton.bones;
    check(bones.every((b) => b && b.isBone), 'a skeleton entry is not a THREE.Bone');
    if (expected.bones !== null)
        check(bones.length === expected.bones,
              `the skeleton has ${bones.length} bones, expected ${expected.bones}`);
    const roots = bones.filter((b) => !(b.parent && b.parent.isBone));
    if (expected.roots !== null)
        check(roots.length === expected.roots,
              `the bone hierarchy has ${roots.length} roots, expected ${expected.roots}`);
    // Every bone reaches the scene (the hierarchy is in the scene graph, so it is drawn).
    for (const b of roots) {
        let o = b;
        while (o.parent) o = o.parent;
        check(o === scene, `root bone ${b.name} is not in the scene`);
    }

    check(skeleton.boneInverses.length === bones.length,
          `${skeleton.boneInverses.length} boneInverses for ${bones.length} bones`);
    const product = new THREE.Matrix4();
    let worstBind = 0;
    skeleton.boneInverses.forEach((m, i) => {
        if (!check(m.elements.every(Number.isFinite), `boneInverses[${i}] is not finite`)) return;
        // At rest, inverse bind matrix x bone world matrix is the identity (the mesh node is a
        // root with no transform).
        product.multiplyMatrices(bones[i].matrixWorld, m);
        const e = product.elements;
        for (let k = 0; k < 16; ++k) {
            const identity = k % 5 === 0 ? 1 : 0;
            worstBind = Math.max(worstBind, Math.abs(e[k] - identity));
        }
    });
    check(worstBind < 1e-3, `bone world matrix x boneInverse differs from the identity by ` +
                            `${worstBind}`);

    let vertices = 0;
    let triangles = 0;
    for (const mesh of skinned) {
        const g = mesh.geometry;
        for (const name of ['position', 'normal', 'uv', 'skinIndex', 'skinWeight'])
            check(g.getAttribute(name) !== undefined, `${mesh.name}: no ${name} attribute`);
        const position = g.getAttribute('position');
        const skinIndex = g.getAttribute('skinIndex');
        const skinWeight = g.getAttribute('skinWeight');
        if (!position || !skinIndex || !skinWeight) continue;
        vertices = Math.max(vertices, position.count);
        triangles += (g.index ? g.index.count : position.count) / 3;
        check(skinIndex.count === position.count && skinWeight.count === position.count,
              `${mesh.name}: skin attributes and positions differ in count`);
        let badIndex = 0, badWeight = 0, worstRest = 0;
        const bind = new THREE.Vector3();
        const rest = new THREE.Vector3();
        for (let v = 0; v < position.count; ++v) {
            let sum = 0;
            for (let k = 0; k < 4; ++k) {
                const j = skinIndex.getComponent(v, k);
                const w = skinWeight.getComponent(v, k);
                if (w > 0 && !(j >= 0 && j < bones.length)) ++badIndex;
                sum += w;
            }
            if (!(Math.abs(sum - 1) < 1e-3)) ++badWeight;
            bind.fromBufferAttribute(position, v);
            rest.copy(bind);
            mesh.applyBoneTransform(v, rest);
            worstRest = Math.max(worstRest, rest.distanceTo(bind));
        }
        check(badIndex === 0, `${mesh.name}: ${badIndex} vertices name a bone out of range`);
        check(badWeight === 0, `${mesh.name}: ${badWeight} vertices' weights do not sum to 1`);
        check(worstRest < 1e-3, `${mesh.name}: at rest a skinned vertex moves by ${worstRest}`);
    }

    // As a viewer draws it: a SkeletonHelper over the scene (the bones are not under the mesh).
    const helper = new THREE.SkeletonHelper(scene);
    check(helper.bones.length === bones.length,
          `SkeletonHelper shows ${helper.bones.length} bones of ${bones.length}`);

    console.log(`${file}: ${skinned.length} SkinnedMesh, ${bones.length} bones, ` +
                `${roots.length} roots, ${vertices} vertices, ${triangles} triangles ` +
                `(three ${THREE.REVISION})`);
}

for (const f of failures) console.log(`${file}: error: ${f}`);
process.exit(failures.length > 0 ? 1 : 0);
