//! Euclidean distance transform of a cell mask, exact up to a cap, with buffers kept between
//! runs.
//!
//! The costmap only asks whether a cell is closer to an obstacle than a few thresholds, so
//! distances beyond the largest of them need not be known exactly. With a cap of `C` cells both
//! separable passes become short and branch-free: first the distance along each column to the
//! nearest target, capped at `C + 1` (one sweep up and one down, in memory order); then, per
//! row, the minimum over the `2C + 1` columns around each cell of `dx^2 + column distance^2`,
//! a loop the compiler turns into vector instructions.
//!
//! Why the cap is exact: if the nearest target is at squared distance `d <= C^2`, it lies
//! within `C` rows and columns, its column distance is uncapped and the window sees it; any
//! term using a capped column distance is at least `(C + 1)^2 > C^2`. So the windowed minimum
//! equals `d` whenever either is at most `C^2`.

/// Squared distance of a cell farther than the cap from every target (or with none at all).
pub const BEYOND: u32 = u32::MAX;

/// The transform's working memory. Kept by its owner across runs: on a large map a decision
/// would otherwise allocate, and fault in, a grid-sized buffer each time.
#[derive(Debug, Clone, Default)]
pub struct DistanceTransform {
    narrow: Buffers<i16>,
    wide: Buffers<i32>,
    out: Vec<u32>,
}

#[derive(Debug, Clone, Default)]
struct Buffers<T> {
    /// Per cell, rows to the nearest target in the same column at or below it, capped.
    below: Vec<T>,
    /// One row of column distances (nearest target on either side), capped.
    column: Vec<T>,
    /// Their squares, with `cap` cells of padding on each side.
    squares: Vec<T>,
    out: Vec<T>,
}

/// The integer type of the passes: 16 bits when the squares fit, which doubles the cells per
/// vector instruction (and baseline x86-64 has a 16-bit minimum instruction, not a 32-bit one).
trait Distance: Copy + Ord + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self> {
    /// `v`, which the caller guarantees fits.
    fn of(v: usize) -> Self;
    fn to_u32(self) -> u32;
}

impl Distance for i16 {
    #[inline]
    fn of(v: usize) -> Self {
        v as i16
    }
    #[inline]
    fn to_u32(self) -> u32 {
        self as u32
    }
}

impl Distance for i32 {
    #[inline]
    fn of(v: usize) -> Self {
        v as i32
    }
    #[inline]
    fn to_u32(self) -> u32 {
        self as u32
    }
}

impl DistanceTransform {
    /// Squared distances in cells from every cell to the nearest one where `is_target` (dense
    /// row-major index) holds: exact where at most `cap_cells^2`, [`BEYOND`] elsewhere. Calls
    /// `row(y, squared_distances)` once for each row, top row (`y = height - 1`) first.
    /// The work per cell grows with the cap; a cap of `width + height` makes every distance
    /// exact.
    pub fn run(
        &mut self,
        width: usize,
        height: usize,
        cap_cells: usize,
        is_target: impl Fn(usize) -> bool,
        row: impl FnMut(usize, &[u32]),
    ) {
        if width == 0 || height == 0 {
            return;
        }
        // No distance in the grid exceeds its diagonal, so a larger cap changes nothing.
        let cap = cap_cells.min(width + height);
        // The largest value a pass holds is (cap + 1)^2 + cap^2.
        let largest = (cap + 1) * (cap + 1) + cap * cap;
        if largest <= i16::MAX as usize {
            run_with(
                &mut self.narrow,
                &mut self.out,
                width,
                height,
                cap,
                is_target,
                row,
            );
        } else {
            run_with(
                &mut self.wide,
                &mut self.out,
                width,
                height,
                cap,
                is_target,
                row,
            );
        }
    }
}

fn run_with<T: Distance>(
    b: &mut Buffers<T>,
    result: &mut Vec<u32>,
    width: usize,
    height: usize,
    cap: usize,
    is_target: impl Fn(usize) -> bool,
    mut row: impl FnMut(usize, &[u32]),
) {
    let far = T::of(cap + 1);
    let one = T::of(1);
    let zero = T::of(0);
    let cap_sq = T::of(cap * cap);
    b.below.resize(width * height, zero);
    b.column.clear();
    b.column.resize(width, far);
    b.squares.clear();
    b.squares.resize(width + 2 * cap, far * far);
    b.out.resize(width, zero);
    result.resize(width, 0);
    // Upwards: rows to the nearest target at or below, per column.
    for (x, v) in b.below[..width].iter_mut().enumerate() {
        *v = if is_target(x) { zero } else { far };
    }
    for y in 1..height {
        let (done, rest) = b.below.split_at_mut(y * width);
        let prev = &done[(y - 1) * width..];
        for (x, (v, &p)) in rest[..width].iter_mut().zip(prev).enumerate() {
            *v = if is_target(y * width + x) {
                zero
            } else {
                (p + one).min(far)
            };
        }
    }
    // Downwards: the nearest target on either side, then the window along the row.
    for y in (0..height).rev() {
        let below = &b.below[y * width..(y + 1) * width];
        let squares = &mut b.squares[cap..cap + width];
        for ((c, &v), s) in b.column.iter_mut().zip(below).zip(squares) {
            *c = v.min(*c + one).min(far);
            *s = *c * *c;
        }
        let out = &mut b.out[..width];
        out.copy_from_slice(&b.squares[cap..cap + width]);
        for k in 1..=cap {
            let kk = T::of(k * k);
            let left = &b.squares[cap - k..cap - k + width];
            let right = &b.squares[cap + k..cap + k + width];
            for ((o, &l), &r) in out.iter_mut().zip(left).zip(right) {
                *o = (*o).min(l.min(r) + kk);
            }
        }
        for (r, &o) in result.iter_mut().zip(out.iter()) {
            *r = if o > cap_sq { BEYOND } else { o.to_u32() };
        }
        row(y, result);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_force(targets: &[bool], w: usize, x: usize, y: usize) -> Option<u32> {
        targets
            .iter()
            .enumerate()
            .filter(|(_, &t)| t)
            .map(|(i, _)| {
                let (dx, dy) = ((i % w) as i64 - x as i64, (i / w) as i64 - y as i64);
                (dx * dx + dy * dy) as u32
            })
            .min()
    }

    fn transform(dt: &mut DistanceTransform, targets: &[bool], w: usize, cap: usize) -> Vec<u32> {
        let h = targets.len() / w;
        let mut got = vec![0; w * h];
        let mut rows = Vec::new();
        dt.run(
            w,
            h,
            cap,
            |i| targets[i],
            |y, row| {
                rows.push(y);
                got[y * w..(y + 1) * w].copy_from_slice(row);
            },
        );
        assert_eq!(rows, (0..h).rev().collect::<Vec<_>>());
        got
    }

    #[test]
    fn distances_are_exact_up_to_the_cap_and_beyond_after() {
        let mut dt = DistanceTransform::default();
        for &(w, h, seed, cap) in &[
            (13usize, 9usize, 1usize, 100usize),
            (31, 17, 3, 3),
            (5, 40, 11, 2),
            (40, 5, 7, 6),
            (60, 50, 13, 4),
            (1, 1, 1, 0),
        ] {
            let targets: Vec<bool> = (0..w * h).map(|i| (i * seed + i / 7) % 97 == 0).collect();
            let got = transform(&mut dt, &targets, w, cap);
            for y in 0..h {
                for x in 0..w {
                    let want = match brute_force(&targets, w, x, y) {
                        Some(d) if d as usize <= cap * cap => d,
                        _ => BEYOND,
                    };
                    assert_eq!(got[y * w + x], want, "{w}x{h} cap {cap} at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn without_targets_everything_is_beyond() {
        let mut dt = DistanceTransform::default();
        assert!(transform(&mut dt, &[false; 6], 3, 10)
            .iter()
            .all(|&d| d == BEYOND));
    }

    #[test]
    fn a_column_without_targets_takes_its_distance_from_the_side() {
        let (w, h) = (3, 4);
        let mut targets = vec![false; w * h];
        targets[w] = true;
        let d = transform(&mut DistanceTransform::default(), &targets, w, 8);
        assert_eq!(d[w + 2], 4);
        assert_eq!(d[3 * w + 2], 4 + 4);
        assert_eq!(d[w], 0);
    }
}
