// Map labels placed so that none covers another: the most important first (rooms, then the
// selected object, then the others), each tried at a few spots around its anchor; a label
// that fits nowhere is left out, and zooming in makes room for it.

// Spots around an object's marker, as [dx, dy, align] from the anchor (screen pixels):
// right above (the usual), right below, left above, left below, above, below.
export const OBJECT_SPOTS = [
  [7, -8, "left"], [7, 8, "left"], [-7, -8, "right"], [-7, 8, "right"], [0, -16, "center"], [0, 16, "center"],
];
// A room's name sits on its centroid, or just above or below it.
export const ROOM_SPOTS = [[0, 0, "center"], [0, -16, "center"], [0, 16, "center"]];

const PAD_PX = 2;

/** The box of `text` (width `w`, line height `h`) at a spot of the anchor (`x`, `y`). */
function box(x, y, [dx, dy, align], w, h) {
  const left = align === "left" ? x + dx : align === "right" ? x + dx - w : x + dx - w / 2;
  return { left: left - PAD_PX, top: y + dy - h / 2 - PAD_PX, right: left + w + PAD_PX, bottom: y + dy + h / 2 + PAD_PX };
}

function overlaps(a, b) {
  return a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;
}

/**
 * Places `requests` (in priority order; each `{text, x, y, font, color, spots, kind}`) on a
 * `width` x `height` canvas, measuring with `ctx`. Returns `{placed, hidden}`: the placed ones
 * with their `box` and `spot`, and how many fitted nowhere.
 */
export function placeLabels(ctx, requests, width, height, lineHeight = 14) {
  const placed = [];
  let hidden = 0;
  for (const r of requests) {
    ctx.font = r.font;
    const w = ctx.measureText(r.text).width;
    let fitted = null;
    for (const spot of r.spots) {
      const b = box(r.x, r.y, spot, w, lineHeight);
      if (b.left < 0 || b.top < 0 || b.right > width || b.bottom > height) continue;
      if (placed.some((p) => overlaps(p.box, b))) continue;
      fitted = { ...r, box: b, spot };
      break;
    }
    if (fitted) placed.push(fitted);
    else hidden += 1;
  }
  return { placed, hidden };
}
