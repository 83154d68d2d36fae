// Colour maps, the lux scale of the painted and achieved views, and the legend under them.
import { isPainted, paintedValue } from "./paint.js";

export function turbo(x) {  // Google's Turbo colour map, polynomial fit; x in [0, 1]
  x = Math.min(1, Math.max(0, x));
  const r = 0.13572138 + x * (4.61539260 + x * (-42.66032258 + x * (132.13108234 + x * (-152.94239396 + x * 59.28637943))));
  const g = 0.09140261 + x * (2.19418839 + x * (4.84296658 + x * (-14.18503333 + x * (4.27729857 + x * 2.82956604))));
  const b = 0.10667330 + x * (12.64194608 + x * (-60.58204836 + x * (110.36276771 + x * (-89.90310912 + x * 27.34824973))));
  return [r, g, b].map((v) => Math.min(1, Math.max(0, v)));
}
export function diverging(x) {  // -1 (too dark: blue) .. 0 (white) .. +1 (too bright: red)
  x = Math.min(1, Math.max(-1, x));
  return x < 0 ? [1 + 0.78 * x, 1 + 0.6 * x, 1 + 0.16 * x] : [1 - 0.16 * x, 1 - 0.72 * x, 1 - 0.72 * x];
}
function niceMax(x) {
  const p = 10 ** Math.floor(Math.log10(x)), m = x / p;
  return (m <= 1 ? 1 : m <= 2 ? 2 : m <= 2.5 ? 2.5 : m <= 5 ? 5 : 10) * p;
}

// The top of the lux scale, one for the painted and the achieved views: twice the highest painted value
// (what is asked sits mid-scale, room above it for too much light), so a locate or an edit never moves
// it. With nothing painted, most of the achieved light; with neither, none (null).
export function scaleTop(S) {
  let top = 0;
  for (let f = 0; f < S.F; f++) if (isPainted(S, f)) top = Math.max(top, paintedValue(S, f));
  if (top > 0) return niceMax(2 * top);
  if (!S.achieved) return null;
  const lit = Array.from(S.achieved).sort((a, b) => a - b), high = lit[Math.floor(0.99 * (lit.length - 1))];
  return high > 0 ? niceMax(high) : null;
}

// The legend: the colour bar and its labels (HTML, so they can be read), or a line saying why there is none.
export function drawLegend(S, difference) {
  const canvas = document.getElementById("legend"), g = canvas.getContext("2d"), w = canvas.width;
  const labels = document.querySelectorAll("#legend-labels span");
  g.clearRect(0, 0, w, canvas.height);
  const text = difference ? ["-50 % (too dark)", "met", "+50 % (too bright)"]
    : S.vmax === null ? ["", "nothing painted yet: paint a level to set the scale", ""]
      : ["0 lx", `${S.vmax / 2} lx`, `${S.vmax} lx`];
  labels.forEach((span, k) => { span.textContent = text[k]; });
  if (!difference && S.vmax === null) return;
  for (let x = 0; x < w; x++) {
    const rgb = difference ? diverging(2 * x / (w - 1) - 1) : turbo(x / (w - 1));
    g.fillStyle = `rgb(${rgb.map((v) => Math.round(255 * v)).join(",")})`;
    g.fillRect(x, 0, 1, canvas.height);
  }
}
