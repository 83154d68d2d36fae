// The paint: per mesh face a level, a minimum and a maximum (lux, NaN = not given) and the rule of a loaded
// paint spec that painted it (-1: none, else an index into the names), and its binary message (TLPAINT1).
export const nanArray = (n) => new Float32Array(n).fill(NaN);

export function emptyPaint(F) {
  return { level: nanArray(F), lower: nanArray(F), upper: nanArray(F), region: new Int32Array(F).fill(-1), names: [] };
}
export function isPainted(S, f) { return !(isNaN(S.level[f]) && isNaN(S.lower[f]) && isNaN(S.upper[f])); }
export function paintedValue(S, f) {  // what a face asks for (the report's reference): its level, else minimum, else maximum
  const l = S.level[f], lo = S.lower[f], hi = S.upper[f];
  return !isNaN(l) ? l : !isNaN(lo) ? lo : hi;
}
export function paintedCount(S) { let n = 0; for (let f = 0; f < S.F; f++) n += isPainted(S, f); return n; }
// A face's paint as one value [level, lower, upper, region], read and written whole (strokes, undo).
export function faceOf(S, f) { return [S.level[f], S.lower[f], S.upper[f], S.region[f]]; }
export function setFaceTo(S, f, quad) { [S.level[f], S.lower[f], S.upper[f], S.region[f]] = quad; }

// TLPAINT1, uint32 F, float32 level[F], lower[F], upper[F], int32 region[F], the names as UTF-8 JSON.
export function encodePaint(S) {
  const F = S.F, names = new TextEncoder().encode(JSON.stringify(S.names));
  const buffer = new ArrayBuffer(12 + 16 * F + names.length), view = new DataView(buffer);
  new Uint8Array(buffer, 0, 8).set(new TextEncoder().encode("TLPAINT1"));
  view.setUint32(8, F, true);
  const values = new Float32Array(buffer, 12, 3 * F);
  values.set(S.level, 0); values.set(S.lower, F); values.set(S.upper, 2 * F);
  new Int32Array(buffer, 12 + 12 * F, F).set(S.region);
  new Uint8Array(buffer, 12 + 16 * F).set(names);
  return buffer;
}
export function decodePaint(buffer, F) {  // the same message (the region and names optional) as emptyPaint's fields
  const magic = new TextDecoder().decode(new Uint8Array(buffer, 0, 8));
  if (magic !== "TLPAINT1" || new DataView(buffer).getUint32(8, true) !== F) throw new Error("the server sent no paint of this mesh");
  const values = new Float32Array(buffer.slice(12, 12 + 12 * F)), paint = emptyPaint(F);
  paint.level.set(values.subarray(0, F)); paint.lower.set(values.subarray(F, 2 * F)); paint.upper.set(values.subarray(2 * F));
  if (buffer.byteLength > 12 + 12 * F) {
    paint.region.set(new Int32Array(buffer.slice(12 + 12 * F, 12 + 16 * F)));
    paint.names = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 12 + 16 * F)));
  }
  return paint;
}
