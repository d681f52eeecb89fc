// Compiled by `npm run typecheck` (tsc --noEmit): the README's use of the
// API against dymesh.d.ts, so that the types and the module stay in step.
import * as Dymesh from '../dymesh.js';
import DymeshDefault, { DymeshError, type Group, type FrameRate } from '../dymesh.js';

export async function play(bytes: Uint8Array, t: number): Promise<[Float32Array, Float32Array]> {
  await Dymesh.init({ simd: Dymesh.simdSupported() });
  const d: Dymesh.Decoder = await DymeshDefault.decoder(bytes, { wasm: new URL('./dymesh.wasm', import.meta.url) });
  const groups: Group[] = d.groups;
  const first: number = groups[0].triangles.start + groups[0].vertices.count;
  const rate: FrameRate = d.frameRate ?? { numerator: 30, denominator: 1 };
  const start: number = d.startTime ?? 0;
  const duration: number | null = d.duration;
  const f = Math.min(d.frameCount - 1, Math.round(((t - start) * rate.numerator) / rate.denominator));
  const positions = d.decodeFrame(f, new Float32Array(3 * d.vertexCount), { components: d.maxComponents });
  const view: Float32Array = d.decodeFrameView(f, { components: 0 });
  const grid: Int32Array = d.decodeGrid(f);
  const time: number | null = d.frameTime(f);
  const indices: Uint32Array = d.triangles;
  void [first, duration, view, grid, time, indices, d.simd, d.keepsOrder, d.workBytes, d.clusterCount];
  return [positions, d.normals(positions)];
}

export function describe(e: unknown): string {
  if (e instanceof DymeshError) {
    const code: Dymesh.DymeshErrorCode = e.code;
    return `${code} (${e.errno}): ${e.message}`;
  }
  return String(e);
}
