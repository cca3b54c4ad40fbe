// TypeScript declarations of tempomesh-three (web/src/tempomesh-three.mjs), the three.js module
// of tempomesh: volumetric video as an Object3D in a host's scene.
import { Box3, EventDispatcher, Group, Material, Mesh, Object3D, Object3DEventMap, VideoFrameTexture } from 'three';

/** Where the decoder is loaded from and how many workers the page's pool runs. */
export interface ConfigureOptions {
  /** The decoding worker's script (default: worker.js beside the module; another origin is started through a blob). */
  workerUrl?: string | URL | null;
  /** The WebAssembly decoder (default: tempomesh_decoder.wasm beside the worker's decoder module). */
  wasmUrl?: string | URL | null;
  /** Decoding workers shared by every volume of the page (default: the cores less one, 1 to 4). */
  workers?: number | null;
}

/** Sets where the decoder is loaded from, before the first volume loads. */
export function configure(options?: ConfigureOptions): void;

/** What every volume on the page shares, now (null when no volume holds it). */
export interface SharedState {
  workers: number;
  users: number;
  /** The page's smoothed throughput estimate, bits per second (null before a download). */
  throughputBps: number | null;
  /** Volumes that share the link now. */
  streams: number;
  /** The workers' decoding time so far, ms, and the groups decoded. */
  decodeMs: number;
  decodedGroups: number;
}
export function sharedState(): SharedState | null;

export interface TempomeshVolumeOptions {
  /** Start again after the last frame (default true). */
  loop?: boolean;
  /** 'auto' (by the volume's share of the page's throughput, the default) or a rendition index. */
  rendition?: 'auto' | number;
  /** Play once loaded (default false). */
  autoplay?: boolean;
  /** Groups fetched ahead (default 3). */
  ahead?: number;
  /** Under 'auto': the first groups' rendition (default the middle one). */
  start?: number | null;
  /** Play the sound track where the package has one (default true). */
  sound?: boolean;
  muted?: boolean;
  /** 0..1 (default 1). */
  volume?: number;
  /** The picture's clock speed (default 1; the sound plays at 1 only). */
  playbackRate?: number;
  /** Turn the performer's front (the manifest's `front`) to +Z (default true). */
  face?: boolean;
  /** The volume's origin: the feet's centre (default), the bounds' centre, or the stream's own origin. */
  anchor?: 'floor' | 'centre' | 'none';
  /** Metres per stream unit ('auto', the default: from the package's units). */
  scale?: 'auto' | number;
  /** Every frame shown once, one per update (tests, frame-exact captures). */
  step?: boolean;
  /** The mesh's material (default: unlit, both sides); its `map` is set to the volume's texture. */
  material?: Material;
}

export interface TempomeshVolumeState {
  ready: boolean;
  playing: boolean;
  buffering: boolean;
  frameShown: number;
  geometryFrame: number;
  textureFrame: number;
  rendition: number | null;
  renditionId: string | null;
  droppedFrames: number;
  stalls: number;
  stallMs: number;
  longestStallMs: number;
  switches: number;
  loops: number;
  errors: string[];
  /** performance.now() when the first frame was shown, and ms since load() was called. */
  firstFrameMs: number | null;
  firstFrameSinceLoadMs?: number;
  throughputBps: number | null;
  /** Frames shown; the frames of the groups decoded, and their decoding's time: geometry (in the worker) and pictures (VideoDecoder), ms. */
  shownFrames: number;
  decodedFrames: number;
  decodeMs: number;
  pictureMs: number;
  /** When it was decoding: [start, end] in performance.now() ms (the last 200 or more spans). */
  decodeSpans: Array<[number, number]>;
  sound: { present: boolean; blocked: boolean; running: boolean; muted: boolean; volume: number; errors: number };
}

export interface TempomeshVolumeEventMap extends Object3DEventMap {
  ready: {};
  frame: { frame: number; textureFrame: number };
  waiting: {};
  playing: {};
  pause: {};
  seeking: {};
  ended: {};
  rendition: { rendition: number };
  error: { message: string };
  dispose: {};
}

/** A packaged volumetric video (`tempomesh package`) as an Object3D of the host's scene. */
export class TempomeshVolume extends Object3D<TempomeshVolumeEventMap> {
  constructor(manifestUrl: string | URL, options?: TempomeshVolumeOptions);
  readonly type: 'TempomeshVolume';
  /** Loads the manifest and the first group; settles once the first frame is shown on the mesh. */
  load(): Promise<void>;
  play(): void;
  pause(): void;
  /** Jumps to `seconds` into the sequence; the frame at that time is shown once decoded. */
  seek(seconds: number): void;
  /** Seeks to the first frame of the group holding `frame`. */
  seekToGroupOf(frame: number): void;
  /** Call once per host frame before rendering; `time`: the host's clock in seconds (default performance.now() / 1000). */
  update(time?: number): void;
  /** 'auto' or a rendition index. */
  setRendition(choice: 'auto' | number): void;
  /** Lets the sound play where the browser waits for a gesture (call from one). */
  unlockSound(): Promise<void>;
  /** Frees workers (with the last volume), decoders, VideoFrames, sound, GPU geometry and texture. */
  dispose(): void;

  /** The frame shown (-1 before the first). */
  readonly frame: number;
  /** The frame the shown picture belongs to (-1 before the first). */
  readonly textureFrame: number;
  /** The clock, seconds into the sequence (setting it seeks). */
  currentTime: number;
  /** Seconds (NaN before load). */
  readonly duration: number;
  readonly playing: boolean;
  readonly paused: boolean;
  loop: boolean;
  playbackRate: number;
  muted: boolean;
  volume: number;
  /** The rendition shown (null before the first frame); set 'auto' or an index. */
  get rendition(): number | null;
  set rendition(choice: 'auto' | number);
  readonly renditions: ReadonlyArray<{ id: string; bandwidth_bps: number; average_bandwidth_bps: number; texture?: { width: number; height: number } }>;
  /** The performer's front in the stream's coordinates. */
  readonly front: [number, number, number];
  /** The bounds over the whole sequence in the volume's frame. */
  readonly boundingBox: Box3;
  readonly mesh: Mesh;
  readonly content: Group;
  readonly texture: VideoFrameTexture;
  readonly material: Material;
  readonly state: Readonly<TempomeshVolumeState>;
  readonly manifest: any;
}
