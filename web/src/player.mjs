// The player's page (web/index.html, what `tempomesh serve` serves): one user of the three.js
// module (web/src/volume.mjs). It makes a renderer, a scene, a camera on the performer's front
// and orbit controls, adds one TempomeshVolume and drives it from its own animation loop. The
// tests and the page's controls read `state` and `history` (the volume's).
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { TempomeshVolume } from './volume.mjs';

export class Player {
  /**
   * @param {HTMLElement} container where the canvas goes
   * @param {string} manifestUrl
   * @param {object} options TempomeshVolume's (loop, rendition, start, step, sound, muted,
   *   volume), and view ('front', the performer's front, or 'back', 'left', 'right')
   */
  constructor(container, manifestUrl, options = {}) {
    this.container = container;
    this.view = options.view ?? 'front';
    const early = window.tempomeshEarly;
    const url = new URL(manifestUrl, location.href);
    this.volume = new TempomeshVolume(url, {
      ...options,
      // The page started the worker and the manifest's fetch before its bundle ran.
      worker: early && early.worker ? early.worker : null,
      manifestResponse: early && early.manifest && early.manifest.url === url.href ? early.manifest.response : null,
    });
    this.listeners = new Set();
    for (const type of ['ready', 'frame', 'waiting', 'playing', 'pause', 'seeking', 'ended', 'rendition', 'error'])
      this.volume.addEventListener(type, () => this.emit());
  }

  get state() { return this.volume.state; }
  get history() { return this.volume.history; }
  get manifest() { return this.volume.manifest; }
  get groupOf() { return this.volume.groupOf; }
  get sound() { return this.volume.sound; }
  get step() { return this.volume.step; }
  set step(v) { this.volume.step = v; }
  get loop() { return this.volume.loop; }
  set loop(v) { this.volume.loop = v; }
  get muted() { return this.volume.muted; }
  set muted(v) { this.volume.muted = v; this.emit(); }
  get volumeLevel() { return this.volume.volume; }
  set volumeLevel(v) { this.volume.volume = v; this.emit(); }

  on(f) { this.listeners.add(f); }
  emit() { for (const f of this.listeners) f(this.state); }
  error(message) { this.volume.error(message); }

  async load() {
    const loading = this.volume.load();
    loading.catch(() => {});
    // The first group's fetch and decoding go on while this thread makes the WebGL context and
    // compiles the shaders, which holds it for a while (hundreds of ms under a software
    // renderer). The first group's pictures are given to their VideoDecoder before that (their
    // fetch is short on a fast connection; no longer than 300 ms is waited for).
    const fed = new Promise((resolve) => {
      const look = () => {
        const first = this.volume.groups.get(0);
        if (first) first.fed.then(resolve);
        else if (!this.volume.disposed) setTimeout(look, 5);
      };
      look();
    });
    await Promise.race([fed, new Promise((r) => setTimeout(r, 300))]);
    this.setupScene();
    this.renderer.compile(this.scene, this.camera);
    performance.mark('tempomesh:scene');
    await loading;
    this.placeCamera();
    this.emit();
    requestAnimationFrame((t) => this.tick(t));
  }

  setupScene() {
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setSize(this.container.clientWidth, this.container.clientHeight);
    this.container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x202428);
    this.scene.add(this.volume);
    this.camera = new THREE.PerspectiveCamera(35, this.container.clientWidth / this.container.clientHeight, 0.01, 100);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    window.addEventListener('resize', () => {
      this.camera.aspect = this.container.clientWidth / this.container.clientHeight;
      this.camera.updateProjectionMatrix();
      this.renderer.setSize(this.container.clientWidth, this.container.clientHeight);
    });
  }

  /** The camera on the performer's front (the volume turns it to +Z), or another side. */
  placeCamera() {
    const box = this.volume.boundingBox;
    const centre = box.getCenter(new THREE.Vector3());
    const diagonal = box.getSize(new THREE.Vector3()).length();
    const side = { front: [0, 0, 1], back: [0, 0, -1], left: [-1, 0, 0], right: [1, 0, 0] }[this.view] || [0, 0, 1];
    this.camera.near = diagonal / 100;
    this.camera.far = diagonal * 20;
    this.camera.updateProjectionMatrix();
    this.camera.position.set(centre.x + 1.6 * diagonal * side[0], centre.y, centre.z + 1.6 * diagonal * side[2]);
    this.controls.target.copy(centre);
    this.controls.update();
  }

  play() { this.volume.play(); this.emit(); }
  pause() { this.volume.pause(); this.emit(); }
  /** Jumps to the start of the group holding `frame`. */
  seek(frame) { this.volume.seekToGroupOf(frame); this.emit(); }
  setRendition(choice) { this.volume.setRendition(choice); }
  unlockSound() { return this.volume.unlockSound().then(() => this.emit()); }

  tick(now) {
    requestAnimationFrame((t) => this.tick(t));
    this.volume.update(now / 1000);
    this.renderer.render(this.scene, this.camera);
  }
}
