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

export async function streamed(response: Response): Promise<number> {
  const s: Dymesh.Stream = await Dymesh.stream({ simd: false });
  const reader = response.body!.getReader();
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    const a: Dymesh.Arrival = s.push(value);
    const d: Dymesh.Decoder | null = s.decoder;
    if (a.opened && d !== null && a.frames > 0) d.decodeFrame(a.frames - 1);
    void [a.segments, a.bytesHeld, a.bytesNeeded, a.complete, d?.playableFrames, d?.segmentCount];
  }
  const whole: Dymesh.Decoder = s.finish();
  const fetched: Dymesh.Decoder = await DymeshDefault.fetchStream('scene.dym', {
    onArrival: (d: Dymesh.Decoder, a: Dymesh.Arrival) => void d.decodeFrameView(a.frames - 1),
  });
  return whole.frameCount + fetched.frameCount + s.arrival.frames;
}
