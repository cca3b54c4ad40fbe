// A volume placed in the room, in VR or AR (three's VRButton and ARButton): 1.5 m in front of
// where the viewer stands when the session starts, on the floor ('local-floor'), facing them.
// On a page without WebXR (a desktop browser) the buttons say so and the scene plays on screen.
//   xr.html?manifest=URL   (default packages/a/manifest.json)
// window.xrPage = {renderer, scene, camera, volume, buttons} is what the tests read.
import * as THREE from 'three';
import { ARButton } from 'three/addons/webxr/ARButton.js';
import { VRButton } from 'three/addons/webxr/VRButton.js';
import { TempomeshVolume } from 'tempomesh-three';

const params = new URLSearchParams(location.search);
const renderer = new THREE.WebGLRenderer({ antialias: true, alpha: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.xr.enabled = true;
renderer.xr.setReferenceSpaceType('local-floor');
document.body.prepend(renderer.domElement);

const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(60, window.innerWidth / window.innerHeight, 0.05, 50);
camera.position.set(0, 1.6, 0); // eye height, until the headset's pose takes over
scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.5));

const volume = new TempomeshVolume(new URL(params.get('manifest') || 'packages/a/manifest.json', location.href), {
  loop: true,
  autoplay: true,
});
volume.position.set(0, 0, -1.5); // its front (+Z) towards the viewer at the origin
scene.add(volume);

// Immersive sessions: VR over a virtual room, AR over the real one (the page's clear colour
// transparent); sound can start on the button's click (a user's gesture).
const vr = VRButton.createButton(renderer);
const ar = ARButton.createButton(renderer, { optionalFeatures: ['local-floor'] });
ar.style.left = 'calc(50% + 80px)';
vr.style.left = 'calc(50% - 180px)';
document.body.append(vr, ar);
for (const b of [vr, ar]) b.addEventListener('click', () => volume.unlockSound());
renderer.xr.addEventListener('sessionstart', () => { scene.background = null; });

const info = document.getElementById('info');
window.xrPage = { THREE, renderer, scene, camera, volume, buttons: { vr, ar }, errors: [] };
volume.addEventListener('error', (e) => window.xrPage.errors.push(e.message));
volume.load().then(() => { info.textContent = ''; }, (e) => { info.textContent = e.message; });

// The host's clock: the animation loop's time (ms; the XR session's frame time in XR).
renderer.setAnimationLoop((ms) => {
  volume.update(ms / 1000);
  renderer.render(scene, camera);
});
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});
