// A host written in TypeScript against tempomesh-three's declarations (web/src/tempomesh-three.d.ts)
// and three's (@types/three): compiled by tests/web/types_test.mjs. The lines marked as
// expected errors must be errors (tsc fails where one is not): the declarations are not loose.
import * as THREE from 'three';
import { TempomeshVolume, configure, sharedState } from 'tempomesh-three';

configure({ workerUrl: 'https://cdn.example.com/tempomesh/worker.js', wasmUrl: new URL('https://cdn.example.com/x.wasm'), workers: 2 });

const renderer = new THREE.WebGLRenderer();
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(40, 1, 0.1, 100);
const volume = new TempomeshVolume('https://example.com/liam/manifest.json', {
  loop: true, rendition: 'auto', autoplay: false, anchor: 'floor', scale: 'auto', face: true,
  material: new THREE.MeshBasicMaterial(),
});
scene.add(volume);
volume.position.set(1, 0, -2);
volume.mesh.castShadow = true;

volume.addEventListener('frame', (e) => {
  const shown: number = e.frame;
  const picture: number = e.textureFrame;
  if (shown !== picture) console.warn('out of step');
});
volume.addEventListener('error', (e) => console.error(e.message));
volume.addEventListener('ready', () => volume.play());

async function main(): Promise<void> {
  await volume.load();
  volume.seek(volume.duration / 2);
  volume.currentTime = 1.5;
  volume.rendition = 'auto';
  volume.rendition = 1;
  const r: number | null = volume.rendition;
  volume.muted = true;
  volume.volume = 0.5;
  volume.playbackRate = 2;
  const box: THREE.Box3 = volume.boundingBox;
  const [x, , z]: [number, number, number] = volume.front;
  const frames: number = volume.state.decodedFrames + (r ?? 0) + box.min.x + x + z;
  console.log(frames, sharedState()?.workers, volume.frame, volume.textureFrame);
  renderer.setAnimationLoop((ms: number) => {
    volume.update(ms / 1000);
    renderer.render(scene, camera);
  });
  volume.pause();
  volume.dispose();
}
void main();

// @ts-expect-error: the frame shown is read-only
volume.frame = 3;
// @ts-expect-error: a rendition is 'auto' or an index
volume.rendition = 'best';
// @ts-expect-error: the manifest's URL is a string or a URL
new TempomeshVolume(42);
// @ts-expect-error: no such option value
new TempomeshVolume('m.json', { anchor: 'top' });
// @ts-expect-error: a frame event's frame is a number
volume.addEventListener('frame', (e) => { const s: string = e.frame; console.log(s); });
