// A host's own three.js scene (a floor, lights, shadows, its camera and controls, its render
// loop) with volumes in it: two by default, at different places and times. Which packages:
//   host.html?a=URL&b=URL        (default packages/a/manifest.json and packages/b/manifest.json)
//   host.html?n=4                (four volumes in a row, the packages taken in turn; 0: none)
//   &step=1 (one frame per rendered frame), &rendition=K, &autoplay=0, &shadows=0
// The page is window.host = {THREE, scene, camera, renderer, volumes, frames}: `frames` logs,
// for every frame the host renders, each volume's frame, texture frame and clock (what the
// tests read).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { TempomeshVolume } from 'tempomesh-three';

const params = new URLSearchParams(location.search);
const urls = [params.get('a') || 'packages/a/manifest.json', params.get('b') || 'packages/b/manifest.json'];
const count = Math.max(0, Math.min(8, Number(params.get('n') ?? 2)));

const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.shadowMap.enabled = params.get('shadows') !== '0';
renderer.shadowMap.type = THREE.PCFShadowMap;
document.body.prepend(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1e22);
scene.fog = new THREE.Fog(0x1b1e22, 8, 20);
const camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.05, 50);
camera.position.set(0, 1.5, 4.2 + 0.4 * count);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0.95, 0);
controls.update();

scene.add(new THREE.HemisphereLight(0xdde6ff, 0x30281e, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(2.5, 5, 3);
sun.castShadow = true;
sun.shadow.mapSize.set(1024, 1024);
Object.assign(sun.shadow.camera, { left: -4, right: 4, top: 4, bottom: -1, near: 0.5, far: 15 });
scene.add(sun);
const floor = new THREE.Mesh(new THREE.CircleGeometry(6, 64), new THREE.MeshStandardMaterial({ color: 0x50565c, roughness: 0.9 }));
floor.rotation.x = -Math.PI / 2;
floor.receiveShadow = true;
scene.add(floor);

// The volumes: side by side, turned a little towards the middle; each its own clock.
const volumes = [];
for (let k = 0; k < count; k += 1) {
  const v = new TempomeshVolume(new URL(urls[k % urls.length], location.href), {
    loop: true,
    step: params.get('step') === '1',
    rendition: params.has('rendition') ? Number(params.get('rendition')) : 'auto',
    sound: k === 0, // one voice at a time
  });
  const x = (k - (count - 1) / 2) * 1.3;
  v.position.set(x, 0, 0);
  v.rotation.y = -0.25 * x;
  v.mesh.castShadow = true;
  scene.add(v);
  volumes.push(v);
}

const frames = [];
const info = document.getElementById('info');
window.host = { THREE, scene, camera, renderer, volumes, frames, log: true, ready: false, errors: [] };
for (const v of volumes) v.addEventListener('error', (e) => window.host.errors.push(e.message));

Promise.all(volumes.map((v) => v.load())).then(() => {
  // The second starts half-way through (a different time), the others in between.
  volumes.forEach((v, k) => { if (k > 0) v.seek((v.duration * k) / (volumes.length * 2)); });
  if (params.get('autoplay') !== '0') for (const v of volumes) v.play();
  window.host.ready = true;
}, (e) => {
  window.host.errors.push(e.message);
  info.textContent = e.message;
});

// The host's clock: the animation loop's time (ms; an XR session's own frame time in XR).
renderer.setAnimationLoop((ms) => {
  for (const v of volumes) v.update(ms / 1000);
  controls.update();
  renderer.render(scene, camera);
  if (window.host.ready && window.host.log) {
    frames.push(volumes.map((v) => ({ frame: v.frame, textureFrame: v.textureFrame, time: v.currentTime, rendition: v.rendition })));
    if (frames.length > 5000) frames.shift();
    info.textContent = volumes.map((v, k) => `${String.fromCharCode(65 + k)}: frame ${v.frame} (${v.currentTime.toFixed(2)} s of ${v.duration.toFixed(2)}), r${v.rendition}`).join('\n');
  }
});

window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});
const play = document.getElementById('play');
play.onclick = () => {
  const playing = volumes.some((v) => v.playing);
  for (const v of volumes) (playing ? v.pause() : v.play());
  play.textContent = playing ? 'Play' : 'Pause';
};
document.getElementById('sound').onclick = () => volumes[0].unlockSound();
