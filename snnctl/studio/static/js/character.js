// A shaded humanoid built from the motion's own BVH-style skeleton (no rigged model is available).
//
// Every joint is a THREE.Group placed at its offset from its parent; the joint's rotation is the
// product of one axis-angle quaternion per rotation channel, in channel order (the BVH intrinsic
// Euler convention, e.g. ZYX = Rz·Ry·Rx). Each bone (parent → child offset) gets a mesh attached to
// the parent's group, so it moves with the bone: ellipsoids for the vertical bones of the trunk, a
// sphere for the topmost bone (the head), capsules for limbs, small spheres at the joints.
// Sizes are fractions of the rest-pose height, and the whole figure is scaled to FIGURE_HEIGHT, so
// metres (DeepMimic) and inches (CMU BVH) look the same.
import * as THREE from 'three';

export const FIGURE_HEIGHT = 1.7;
const AXES = { X: new THREE.Vector3(1, 0, 0), Y: new THREE.Vector3(0, 1, 0), Z: new THREE.Vector3(0, 0, 1) };
const UP = new THREE.Vector3(0, 1, 0);

function restPositions(joints) {
  const pos = new Map();
  for (const j of joints) {
    const p = new THREE.Vector3(...j.offset);
    if (j.parent !== null) p.add(pos.get(j.parent));
    pos.set(j.name, p);
  }
  return pos;
}

export function skeletonGeometry(motion) {
  // Height, lateral axis (the horizontal axis of widest spread) and ground of the rest pose.
  const pos = restPositions(motion.joints);
  const box = new THREE.Box3();
  for (const p of pos.values()) box.expandByPoint(p);
  const size = box.getSize(new THREE.Vector3());
  const height = Math.max(size.y, 1e-6);
  const lateral = size.x >= size.z ? 'x' : 'z';
  return { pos, box, height, lateral };
}

export function buildCharacter(motion, { color = 0x8fb8ff, opacity = 1 } = {}) {
  const { pos, box, height, lateral } = skeletonGeometry(motion);
  const H = height;
  const scale = FIGURE_HEIGHT / H;
  const group = new THREE.Group();           // placed by the caller (side by side or overlaid)
  const figure = new THREE.Group();          // motion units inside, scaled to FIGURE_HEIGHT
  figure.scale.setScalar(scale);
  group.add(figure);
  const nodes = new Map();
  const dofIndex = new Map(motion.dof_names.map((d, i) => [d, i]));
  const channels = new Map();                // joint → [[axis vector, dof column], ...]
  const meshesOf = new Map();                // joint → meshes it moves (its bones + its ball)
  const baseMaterial = () => new THREE.MeshStandardMaterial({
    color, roughness: 0.55, metalness: 0.05, transparent: opacity < 1, opacity, depthWrite: opacity >= 1 });
  const material = baseMaterial();
  const pickables = [];
  let topY = -Infinity, topBone = null;
  for (const j of motion.joints) {
    if (j.parent !== null && pos.get(j.name).y > topY) { topY = pos.get(j.name).y; topBone = j.name; }
  }
  const rootRest = pos.get(motion.joints[0].name), midX = rootRest.x, midZ = rootRest.z;

  function addMesh(jointName, mesh) {
    mesh.userData.joint = jointName;
    mesh.castShadow = true;
    nodes.get(jointName).add(mesh);
    if (!meshesOf.has(jointName)) meshesOf.set(jointName, []);
    meshesOf.get(jointName).push(mesh);
    pickables.push(mesh);
  }

  for (const j of motion.joints) {
    const node = new THREE.Group();
    node.name = j.name;
    node.position.set(...j.offset);
    (j.parent === null ? figure : nodes.get(j.parent)).add(node);
    nodes.set(j.name, node);
    channels.set(j.name, j.channels.filter(c => c.endsWith('rotation'))
      .map(c => [AXES[c[0]], dofIndex.get(`${j.name}.${c[0].toLowerCase()}`)]));
    if (j.end_site) continue;
    const ball = new THREE.Mesh(new THREE.SphereGeometry(0.028 * H, 16, 12), material);
    addMesh(j.name, ball);
  }
  for (const j of motion.joints) {
    if (j.parent === null) continue;
    const off = new THREE.Vector3(...j.offset);
    const L = off.length();
    if (L < 0.02 * H) continue;             // zero-length helper joints (CMU LHipJoint...)
    const a = pos.get(j.parent), b = pos.get(j.name);
    const dir = off.clone().normalize();
    const vertical = Math.abs(dir.y) > 0.8;
    const central = Math.hypot(a.x - midX, a.z - midZ) < 0.06 * H && Math.hypot(b.x - midX, b.z - midZ) < 0.08 * H;
    const lowY = box.min.y + 0.45 * H, highY = box.min.y + 0.9 * H;
    let mesh;
    if (j.name === topBone) {                                 // head
      mesh = new THREE.Mesh(new THREE.SphereGeometry(0.075 * H, 24, 18), material);
      mesh.position.copy(off).multiplyScalar(0.6);
    } else if (vertical && central && L > 0.06 * H && Math.min(a.y, b.y) >= lowY - 0.02 * H
               && Math.max(a.y, b.y) <= highY) {
      mesh = new THREE.Mesh(new THREE.SphereGeometry(1, 24, 16), material);   // trunk: an ellipsoid
      const wide = (Math.max(a.y, b.y) > box.min.y + 0.72 * H ? 0.105 : 0.085) * H, deep = 0.06 * H;
      mesh.scale.set(lateral === 'x' ? wide : deep, 0.5 * L + 0.025 * H, lateral === 'x' ? deep : wide);
      mesh.position.copy(off).multiplyScalar(0.5);
      mesh.quaternion.setFromUnitVectors(UP, dir);
    } else {                                                  // limb: a capsule
      const legs = Math.max(a.y, b.y) < lowY;
      const r = (legs ? 0.034 : 0.024) * H * (Math.min(a.y, b.y) < box.min.y + 0.08 * H ? 0.8 : 1);
      mesh = new THREE.Mesh(new THREE.CapsuleGeometry(r, Math.max(L - 2 * r, 1e-3), 6, 14), material);
      mesh.position.copy(off).multiplyScalar(0.5);
      mesh.quaternion.setFromUnitVectors(UP, dir);
    }
    addMesh(j.parent, mesh);
  }

  const q = new THREE.Quaternion();
  const root = motion.joints[0];
  function setPose(angles, rootPosition) {
    for (const j of motion.joints) {
      const node = nodes.get(j.name);
      node.quaternion.identity();
      for (const [axis, col] of channels.get(j.name)) node.quaternion.multiply(q.setFromAxisAngle(axis, angles[col]));
    }
    const r = nodes.get(root.name);
    r.position.set(root.offset[0] + rootPosition[0], root.offset[1] + rootPosition[1], root.offset[2] + rootPosition[2]);
  }

  const highlightMaterial = new THREE.MeshStandardMaterial({
    color: 0xf0a030, emissive: 0x7a4200, roughness: 0.5, transparent: opacity < 1, opacity });
  function highlight(jointName) {
    for (const [name, meshes] of meshesOf) for (const m of meshes) m.material = name === jointName ? highlightMaterial : material;
  }

  function rootWorld(target) { return nodes.get(root.name).getWorldPosition(target); }

  return { group, figure, nodes, pickables, setPose, highlight, rootWorld, scale, height: H };
}
