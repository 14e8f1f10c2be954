// character.js — the user's own character (glTF/GLB, VRM 0.x and 1.0)
// playing Kire's motion: bones found by name (Kire, Mixamo "mixamorig:*",
// VRM's humanoid table), each turned in the world by the rotation of its
// Kire bone from rest (a BVH's rest pose has no rotation), the hips
// travelling scaled by the two hip heights. Drawn with three.js's WebGL
// renderer where the browser has WebGL, else as its bones on the 2D view.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/GLTFLoader.js';

const KIRE = ['Hips', 'Spine', 'Chest', 'Neck', 'Head', 'LeftShoulder', 'LeftArm', 'LeftForeArm', 'LeftHand', 'RightShoulder',
              'RightArm', 'RightForeArm', 'RightHand', 'LeftUpLeg', 'LeftLeg', 'LeftFoot', 'LeftToeBase', 'RightUpLeg', 'RightLeg',
              'RightFoot', 'RightToeBase'];
// Other names of Kire's joints: Mixamo's upper chest, VRM's humanoid bones.
const ALIAS = { Chest: ['Spine2', 'UpperChest', 'Chest'], Hips: ['Hips', 'Pelvis'] };
const VRM = { hips: 'Hips', spine: 'Spine', chest: 'Chest', upperChest: 'Chest', neck: 'Neck', head: 'Head',
              leftShoulder: 'LeftShoulder', leftUpperArm: 'LeftArm', leftLowerArm: 'LeftForeArm', leftHand: 'LeftHand',
              rightShoulder: 'RightShoulder', rightUpperArm: 'RightArm', rightLowerArm: 'RightForeArm', rightHand: 'RightHand',
              leftUpperLeg: 'LeftUpLeg', leftLowerLeg: 'LeftLeg', leftFoot: 'LeftFoot', leftToes: 'LeftToeBase',
              rightUpperLeg: 'RightUpLeg', rightLowerLeg: 'RightLeg', rightFoot: 'RightFoot', rightToes: 'RightToeBase' };
const plain = (n) => n.replace(/^mixamorig\d*[:_]?/, '').replace(/^.*[:|]/, '');

// Kire joint name -> the character's bone, from VRM's table or the bones' names.
async function mapping(gltf) {
  const map = new Map(), json = gltf.parser.json, ext = json.extensions || {};
  const human = ext.VRMC_vrm ? Object.entries(ext.VRMC_vrm.humanoid.humanBones).map(([k, v]) => [k, v.node])
    : ext.VRM ? ext.VRM.humanoid.humanBones.map((b) => [b.bone, b.node]) : [];
  for (const [name, node] of human) {
    const kire = VRM[name];
    if (kire && !map.has(kire) && !(name === 'chest' && human.some(([n]) => n === 'upperChest')))
      map.set(kire, await gltf.parser.getDependency('node', node));
  }
  if (!map.size) {
    const bones = [];
    gltf.scene.traverse((o) => { if (o.isBone) bones.push(o); });
    const byPlain = new Map(bones.map((b) => [plain(b.name), b]));
    for (const j of KIRE) for (const w of ALIAS[j] || [j]) if (byPlain.has(w) && !map.has(j)) { map.set(j, byPlain.get(w)); break; }
  }
  return map;
}

export async function loadCharacter(buffer) {
  const gltf = await new Promise((ok, bad) => new GLTFLoader().parse(buffer, '', ok, bad));
  const root = gltf.scene;
  root.updateMatrixWorld(true);
  const map = await mapping(gltf);
  if (!map.has('Hips')) throw new Error('no bone of this character has a Kire, Mixamo or VRM name');
  const rest = new Map(); // each mapped bone's world rotation and the hips' height at rest
  for (const [j, b] of map) rest.set(j, b.getWorldQuaternion(new THREE.Quaternion()));
  // The hips' height above the lowest bone at rest (scales the travel against Kire's).
  let low = Infinity;
  root.traverse((o) => { if (o.isBone) low = Math.min(low, o.getWorldPosition(new THREE.Vector3()).y); });
  const hipsY = map.get('Hips').getWorldPosition(new THREE.Vector3()).y - low;
  // Parents before children, so each bone's parent is posed first.
  const order = [];
  root.traverse((o) => { for (const [j, b] of map) if (b === o) order.push(j); });
  return { gltf, root, map, rest, order, hipsY };
}

const q = new THREE.Quaternion(), pq = new THREE.Quaternion(), v = new THREE.Vector3();
// Poses the character as Kire's skeleton (bones by name, positions in cm) is now.
export function poseCharacter(ch, kireBones, kireHipsRestY) {
  for (const j of ch.order) {
    const src = kireBones.get(j), b = ch.map.get(j);
    if (!src) continue;
    src.getWorldQuaternion(q); // the Kire bone's world turn from its rest (BVH rest: no rotation)
    q.multiply(ch.rest.get(j));
    b.parent.getWorldQuaternion(pq);
    b.quaternion.copy(pq.invert().multiply(q));
    if (j === 'Hips') {
      src.getWorldPosition(v).multiplyScalar(ch.hipsY / kireHipsRestY); // travel scaled by the hip heights
      b.parent.worldToLocal(v);
      b.position.copy(v);
    }
    b.updateMatrixWorld(true);
  }
}

let renderer = null, glScene = null, glCamera = null;
// Draws the character with WebGL into canvas; false where the browser has no WebGL.
export function drawCharacter(canvas, ch, yaw, pitch) {
  try {
    if (!renderer) {
      renderer = new THREE.WebGLRenderer({ canvas, antialias: true, alpha: true });
      glScene = new THREE.Scene();
      glScene.add(new THREE.AmbientLight(0xffffff, 0.8));
      const sun = new THREE.DirectionalLight(0xffffff, 1.6);
      sun.position.set(1, 3, 2);
      glScene.add(sun);
      glCamera = new THREE.PerspectiveCamera(35, 4 / 3, 0.05, 100);
    }
    if (ch.root.parent !== glScene) glScene.add(ch.root);
    const W = canvas.clientWidth, H = canvas.clientHeight;
    renderer.setSize(W, H, false);
    glCamera.aspect = W / H;
    glCamera.updateProjectionMatrix();
    const d = 4.5;
    glCamera.position.set(Math.sin(-yaw) * Math.cos(pitch) * d, 0.9 + Math.sin(pitch) * d, Math.cos(-yaw) * Math.cos(pitch) * d);
    glCamera.lookAt(0, 0.9, 0);
    renderer.render(glScene, glCamera);
    return true;
  } catch (e) {
    return false;
  }
}
