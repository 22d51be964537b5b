//! The limits every world file is checked against before any work is done on it
//! (docs/worlds.md, "Limits"). Each is far beyond any real building or floor plan, and small
//! enough that loading, tracing, rasterising and simulating a world at the limit stays within
//! seconds and a few hundred megabytes.

/// Largest JSON world file, bytes (100,000 wall points are about 4 MB).
pub const MAX_WORLD_FILE_BYTES: u64 = 16 << 20;

/// Largest map_server YAML, bytes (real ones are a few hundred bytes).
pub const MAX_MAP_YAML_BYTES: u64 = 64 << 10;

/// Largest map image file, bytes: an ASCII PGM at [`MAX_PIXELS`] with 3-digit samples.
pub const MAX_IMAGE_FILE_BYTES: u64 = 160 << 20;

/// Most pixels in a map image (about 5800 px square), checked from the header before
/// anything is decoded: far beyond any floor plan, small enough that tracing its walls
/// cannot exhaust memory.
pub const MAX_PIXELS: usize = 1 << 25;

/// Largest |x| or |y| of any point in a world (walls, objects, rooms, start, map origin),
/// metres. Beyond it, f64 positions lose the precision of a grid cell's fraction, and cell
/// indices could wrap.
pub const MAX_COORD_M: f64 = 10_000.0;

/// Widest and tallest a world may be (its walls or map, and its start), metres: a 250 m
/// building is 25 million cells at the engine's 5 cm, within its grid limit.
pub const MAX_EXTENT_M: f64 = 250.0;

/// Finest and coarsest map resolution, metres per pixel.
pub const MIN_RESOLUTION_M: f64 = 0.01;
pub const MAX_RESOLUTION_M: f64 = 1.0;

/// Thickest wall a JSON world may give (`wall_thickness_m`), metres: the thickest masonry is
/// about 0.6 m; past 1 m a "wall" is a block of building better drawn as a polygon.
pub const MAX_WALL_THICKNESS_M: f64 = 1.0;

/// Most wall segments in a world: JSON polylines' segments, or those traced from a map
/// (the Willow Garage map traces to about 19,000).
pub const MAX_WALL_SEGMENTS: usize = 200_000;

/// Most objects in a world: the simulator checks every object per beam and per image.
pub const MAX_OBJECTS: usize = 1_000;

/// Largest object radius, metres: objects are furniture-sized, and checking a disc against
/// a map's pixels costs its area in pixels.
pub const MAX_OBJECT_RADIUS_M: f64 = 5.0;

/// Most rooms in a world, and corners per room polygon.
pub const MAX_ROOMS: usize = 1_000;
pub const MAX_ROOM_CORNERS: usize = 10_000;

/// Largest ground-truth grid, cells: refused rather than exhausting memory (a world at
/// [`MAX_EXTENT_M`] is 25 million cells at the 5 cm validation resolution).
pub const MAX_TRUTH_CELLS: usize = 40_000_000;

/// Longest world name, object label or room name, characters.
pub const MAX_NAME_CHARS: usize = 256;

/// Zones in a world file (`engine::map::zones::MAX_ZONES`, which checks each polygon).
pub const MAX_ZONES: usize = 64;
