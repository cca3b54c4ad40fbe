// The player's page (web/index.html): the controls around a Player (web/src/player.mjs, a
// host of the three.js module's TempomeshVolume). The manifest is ?manifest=URL, else
// manifest.json beside the page. The player is window.tempomesh (its .state and .history are
// what the tests read).
import { Player } from './player.mjs';

performance.mark('tempomesh:bundle'); // the bundle (three.js and the player) parsed and running
const params = new URLSearchParams(location.search);
const manifest = params.get('manifest') || 'manifest.json';
const player = new Player(document.getElementById('view'), manifest, {
  rendition: params.get('rendition') || 'auto',
  loop: params.get('loop') !== '0',
  start: params.has('start') ? Number(params.get('start')) : null,
  step: params.get('step') === '1',
  view: params.get('view') || 'front',
  face: params.get('face') !== '0', // 0: the stream's own axes (the camera on its +Z for 'front')
  sound: params.get('sound') !== '0',
  muted: params.get('muted') === '1',
});
window.tempomesh = player;

const $ = (id) => document.getElementById(id);
const play = $('play');
const seek = $('seek');
const rendition = $('rendition');
// The browser's autoplay rule: sound waits for a gesture. Any click or key on the page lets
// it play (the picture plays meanwhile on the page's clock, the mute button showing it).
const unlock = () => { player.unlockSound(); };
document.addEventListener('pointerdown', unlock);
document.addEventListener('keydown', unlock);
play.onclick = () => (player.state.playing ? player.pause() : player.play());
$('mute').onclick = () => {
  if (player.state.sound.blocked) player.unlockSound();
  else player.muted = !player.muted;
};
$('volume').oninput = (e) => { player.volumeLevel = Number(e.target.value); };
document.addEventListener('keydown', (e) => {
  if (e.code === 'Space') { e.preventDefault(); play.onclick(); }
});
seek.oninput = () => player.seek(Number(seek.value));
$('loop').checked = player.loop;
$('loop').onchange = (e) => { player.loop = e.target.checked; };
rendition.onchange = () => player.setRendition(rendition.value);

let shownErrors = 0;
player.on((s) => {
  play.textContent = s.playing ? 'Pause' : 'Play';
  $('buffering').style.display = s.buffering && s.ready ? 'block' : 'none';
  if (s.frameShown >= 0) {
    $('counter').textContent = `frame ${s.frameShown + 1} / ${player.manifest.frames} · ${s.renditionId}`;
    if (document.activeElement !== seek) seek.value = String(s.frameShown);
  }
  const mute = $('mute');
  mute.style.display = s.sound.present ? '' : 'none';
  $('volume').style.display = s.sound.present ? '' : 'none';
  mute.textContent = s.sound.blocked ? '🔇 click for sound' : s.sound.muted ? '🔇' : '🔊';
  mute.title = s.sound.blocked ? 'The browser holds the sound until you click' : 'Mute / unmute';
  if (s.errors.length !== shownErrors) {
    shownErrors = s.errors.length;
    $('errors').textContent = s.errors.slice(-5).join('\n');
  }
});

player.load().then(() => {
  const m = player.manifest;
  seek.max = String(m.frames - 1);
  m.renditions.forEach((r, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    const tex = r.texture ? `, ${r.texture.width}²` : '';
    o.textContent = `${r.id}: ${(r.average_bandwidth_bps / 1e6).toFixed(1)} Mbit/s${tex}`;
    rendition.appendChild(o);
  });
  if (params.get('autoplay') !== '0') player.play();
}, (e) => {
  player.error(e.message);
});
