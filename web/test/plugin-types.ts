// Compiled by `npm run typecheck`: the plugin's README use against
// three/DymeshMeshAnimation.d.ts (and @types/three).
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import * as Dymesh from '../dymesh.js';
import { DymeshMeshAnimationPlugin, DymeshAnimationError, dymeshAnimations, type DymeshAnimation } from '../three/DymeshMeshAnimation.js';

export async function play(url: string, scene: THREE.Scene): Promise<(dt: number) => void> {
  const loader = new GLTFLoader();
  loader.register((parser) => new DymeshMeshAnimationPlugin(parser, { Dymesh, normals: 'auto', strict: false }));
  const gltf = await loader.loadAsync(url);
  scene.add(gltf.scene);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const clip: THREE.AnimationClip | undefined = gltf.animations.find((c) => c.name === 'Walk');
  if (clip) mixer.clipAction(clip).play();
  const clips: DymeshAnimation[] = dymeshAnimations(gltf);
  const first = clips[0];
  if (first) {
    first.update(first.duration / 2);
    const s: number = first.frameAt(0.5);
    const mesh: THREE.Mesh = first.bindings[0].mesh;
    void [s, mesh, first.decoder.frameCount, first.frameRate.numerator, first.playing, first.time];
    first.stop();
  }
  return (dt) => { mixer.update(dt); };
}

export function describe(e: unknown): string {
  return e instanceof DymeshAnimationError ? `${e.code} clip ${e.clip}: ${e.message}` : String(e);
}
