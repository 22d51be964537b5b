// A small line icon per object label of the shipped library (assets/objects), shown in the
// objects list where a detection carries no image crop; other labels get none. Inline SVG,
// drawn in the text colour, so nothing is fetched and no font is needed.

const PATHS = {
  backpack: "M8 7V5a4 4 0 0 1 8 0v2M6 9a3 3 0 0 1 3-3h6a3 3 0 0 1 3 3v11H6zM9 14h6v3H9z",
  bin: "M5 6h14M9 6V4h6v2M7 6l1 14h8l1-14M10 10v7M14 10v7",
  bottle: "M10 2h4v4l2 3v12H8V9l2-3zM8 13h8",
  box: "M3 7l9-4 9 4v10l-9 4-9-4zM3 7l9 4 9-4M12 11v10",
  chair: "M7 3v10h10V3M5 13h14M7 13v8M17 13v8",
  extinguisher: "M9 8h6v13H9zM12 8V5M12 5h5l2 2M10 5h2M9 12h6",
  lamp: "M8 3h8l3 8H5zM12 11v8M8 21h8",
  laptop: "M5 5h14v10H5zM2 19h20l-2-4H4z",
  plant: "M8 15h8l-1 6H9zM12 15V9M12 9c0-4 3-6 6-6 0 4-3 6-6 6zM12 11c0-3-2-5-5-5 0 3 2 5 5 5z",
  robot: "M6 8h12v10H6zM12 8V4M9 12h.01M15 12h.01M9 15h6M4 11v4M20 11v4",
  sofa: "M4 10V7a2 2 0 0 1 2-2h12a2 2 0 0 1 2 2v3M2 11h4v4h12v-4h4v7H2zM4 18v2M20 18v2",
  table: "M3 8h18M5 8v12M19 8v12M5 12h14",
};

const SVG_NS = "http://www.w3.org/2000/svg";

/** An `<svg>` icon for `label`, or null when the library has no such label. */
export function labelIcon(label) {
  const d = typeof label === "string" ? PATHS[label.toLowerCase()] : undefined;
  if (!d) return null;
  const svg = document.createElementNS(SVG_NS, "svg");
  svg.setAttribute("viewBox", "0 0 24 24");
  svg.setAttribute("aria-hidden", "true");
  const path = document.createElementNS(SVG_NS, "path");
  path.setAttribute("d", d);
  svg.append(path);
  return svg;
}
