// Small shared helpers: input checks (the stream is trusted to be well-formed, but a bad
// value must cost one element, not the page), number formatting and colours.

export function finite(v) {
  return typeof v === "number" && Number.isFinite(v);
}

/** [[x, y], ...] with every pair that is not two finite numbers dropped. */
export function points(list) {
  if (!Array.isArray(list)) return [];
  const out = [];
  for (const p of list) {
    if (Array.isArray(p) && finite(p[0]) && finite(p[1])) out.push([p[0], p[1]]);
  }
  return out;
}

export function fmt(v, digits, unit = "") {
  return finite(v) ? `${v.toFixed(digits)}${unit}` : "\u2014";
}

export function pct(v) {
  return finite(v) ? `${(100 * v).toFixed(1)} %` : "\u2014";
}

/** Simulated seconds as "123.4 s" or, past a minute, "12:03.4". */
export function duration(s) {
  if (!finite(s)) return "\u2014";
  if (s < 60) return `${s.toFixed(1)} s`;
  const m = Math.floor(s / 60);
  const rest = s - 60 * m;
  return `${m}:${rest < 10 ? "0" : ""}${rest.toFixed(1)}`;
}

// Viridis stops: a low-to-high ramp that reads in the dark theme and stays clear of the
// red and blue used for the dominant criterion.
const RAMP = [
  [68, 1, 84],
  [59, 82, 139],
  [33, 145, 140],
  [94, 201, 98],
  [253, 231, 37],
];

export function scoreColor(t) {
  const x = Math.min(1, Math.max(0, finite(t) ? t : 0)) * (RAMP.length - 1);
  const i = Math.min(RAMP.length - 2, Math.floor(x));
  const f = x - i;
  const c = RAMP[i].map((a, k) => Math.round(a + (RAMP[i + 1][k] - a) * f));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

export const RAMP_CSS = `linear-gradient(90deg, ${RAMP.map((c) => `rgb(${c.join(",")})`).join(", ")})`;

// Room hues, kept away from the view-map's light blue and the candidates' blue ring.
const ROOM_HUES = [28, 130, 320, 55, 0, 280, 95, 345, 165, 40, 300, 75];

/** A colour per room id, as a function of alpha. */
export function roomColor(id) {
  const n = Number.isInteger(id) ? id : 0;
  const hue = ROOM_HUES[((n % ROOM_HUES.length) + ROOM_HUES.length) % ROOM_HUES.length];
  return (alpha) => `hsla(${hue}, 75%, 58%, ${alpha})`;
}

/** Base64 RGB (3 bytes a pixel, rows from the top) into a canvas; null if it does not fit. */
export function rgbCanvas(image) {
  if (!image || typeof image !== "object") return null;
  const w = image.width_px | 0;
  const h = image.height_px | 0;
  if (w <= 0 || h <= 0 || w * h > 4e6 || typeof image.rgb !== "string") return null;
  let bin;
  try {
    bin = atob(image.rgb);
  } catch (e) {
    console.warn("object image is not base64", e);
    return null;
  }
  if (bin.length < w * h * 3) {
    console.warn(`object image: ${bin.length} bytes for ${w}x${h} pixels`);
    return null;
  }
  const canvas = document.createElement("canvas");
  canvas.width = w;
  canvas.height = h;
  const ctx = canvas.getContext("2d");
  const data = ctx.createImageData(w, h);
  for (let i = 0, j = 0; i < w * h; i++, j += 3) {
    data.data[4 * i] = bin.charCodeAt(j);
    data.data[4 * i + 1] = bin.charCodeAt(j + 1);
    data.data[4 * i + 2] = bin.charCodeAt(j + 2);
    data.data[4 * i + 3] = 255;
  }
  ctx.putImageData(data, 0, 0);
  return canvas;
}
