// tempomesh for three.js: volumetric video (a package made by `tempomesh package`) as an
// Object3D in any scene. Built by scripts/build_web.sh into web/dist/tempomesh-three.mjs, which
// imports three.js by its bare name `three` (map it with an import map or a bundler) and finds
// its worker (worker.js) and WebAssembly decoder beside itself unless `configure` says otherwise.
//
//   import { TempomeshVolume } from 'tempomesh-three';
//   const volume = new TempomeshVolume('https://example.com/liam/manifest.json', { loop: true });
//   scene.add(volume);
//   await volume.load();
//   volume.play();
//   renderer.setAnimationLoop((t) => { volume.update(t / 1000); renderer.render(scene, camera); });
export { TempomeshVolume } from './volume.mjs';
export { configure, sharedState } from './pool.mjs';
