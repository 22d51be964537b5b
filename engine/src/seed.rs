//! One mission seed, split into independent streams for each consumer of randomness.

/// SplitMix64 of `seed` mixed with a stream number: streams of one seed are unrelated, and
/// the same (seed, stream) always gives the same value.
pub fn derive(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

pub const SIMULATOR: u64 = 1;
pub const ENGINE: u64 = 2;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_and_repeat() {
        assert_eq!(derive(1, SIMULATOR), derive(1, SIMULATOR));
        assert_ne!(derive(1, SIMULATOR), derive(1, ENGINE));
        assert_ne!(derive(1, ENGINE), derive(2, ENGINE));
    }
}
