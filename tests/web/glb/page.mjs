// The page glb_test.mjs loads in headless Chromium: three.js's GLTFLoader (with
// its meshopt decoder) reads a .glb, its animation is stepped frame by frame,
// and for each frame the visible meshes' bounding box in the scene (morph
// targets applied as three applies them) is reported; one frame is rendered
// to check that the textures arrived.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

/** The world-space box of a mesh's vertices as three shows them (morphs relative, as in glTF). */
function meshBox(mesh, box) {
  const pos = mesh.geometry.attributes.position;
  const morphs = mesh.geometry.morphAttributes.position || [];
  const w = mesh.morphTargetInfluences || [];
  const v = new THREE.Vector3();
  const m = new THREE.Vector3();
  for (let i = 0; i < pos.count; i++) {
    v.fromBufferAttribute(pos, i);
    for (let t = 0; t < morphs.length; t++) {
      if (w[t] === 0) continue;
      m.fromBufferAttribute(morphs[t], i);
      v.addScaledVector(m, w[t]);
    }
    box.expandByPoint(v.applyMatrix4(mesh.matrixWorld));
  }
}

window.inspectGlb = async (url, fps) => {
  const loader = new GLTFLoader();
  loader.setMeshoptDecoder(MeshoptDecoder);
  const gltf = await loader.loadAsync(url);
  const scene = gltf.scene;
  const meshes = [];
  scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  const clip = gltf.animations[0];
  const mixer = new THREE.AnimationMixer(scene);
  if (clip) mixer.clipAction(clip).play();
  const frames = [];
  const count = clip ? Math.round(clip.duration * fps) : 1;
  for (let k = 0; k < count; k++) {
    mixer.setTime(k / fps);
    scene.updateMatrixWorld(true);
    const box = new THREE.Box3();
    let visible = 0;
    for (const mesh of meshes) {
      if (Math.abs(mesh.matrixWorld.determinant()) < 1e-30) continue;  // scaled to nothing: hidden
      visible++;
      meshBox(mesh, box);
    }
    frames.push({ visible, min: box.min.toArray(), max: box.max.toArray() });
  }
  // Render the first frame: unlit textured meshes cover pixels in colour.
  mixer.setTime(0);
  scene.updateMatrixWorld(true);
  const renderer = new THREE.WebGLRenderer({ preserveDrawingBuffer: true });
  renderer.setSize(128, 128);
  document.body.appendChild(renderer.domElement);
  const box = new THREE.Box3().setFromObject(scene);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  const c = box.getCenter(new THREE.Vector3());
  camera.position.set(c.x, c.y, c.z + 3 * box.getSize(new THREE.Vector3()).length());
  camera.lookAt(c);
  renderer.setClearColor(0x000000);
  renderer.render(scene, camera);
  const gl = renderer.getContext();
  const px = new Uint8Array(128 * 128 * 4);
  gl.readPixels(0, 0, 128, 128, gl.RGBA, gl.UNSIGNED_BYTE, px);
  let covered = 0;
  for (let i = 0; i < px.length; i += 4) if (px[i] + px[i + 1] + px[i + 2] > 0) covered++;
  const textures = new Set();
  for (const mesh of meshes) if (mesh.material.map && mesh.material.map.image) textures.add(mesh.material.map.image.width);
  return {
    meshes: meshes.length,
    morphTargets: meshes.reduce((n, m) => n + (m.geometry.morphAttributes.position || []).length, 0),
    duration: clip ? clip.duration : 0,
    unlit: meshes.every((m) => !m.material.map || m.material.type === 'MeshBasicMaterial'),
    textured: meshes.filter((m) => m.material.map && m.material.map.image && m.material.map.image.width > 0).length,
    covered,
    frames,
  };
};
window.pageReady = true;
