//! Stable hashes for run ids and seeds. std's `DefaultHasher`/`RandomState` may change between
//! Rust versions (and `RandomState` is randomised per process), so ids and seeds use FNV-1a (64
//! bit) and the SplitMix64 finaliser, both fixed by their definitions.

/// FNV-1a, 64 bit, of the bytes.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The SplitMix64 output function (one step from state `x`).
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Seed of replicate `replicate` of the point with canonical key `point_key` in a sweep with
/// seed `sweep_seed`. Depends on nothing else, so adding points or replicates never changes it.
pub fn run_seed(sweep_seed: u64, point_key: &str, replicate: usize) -> u64 {
    let mut h = splitmix64(sweep_seed);
    h ^= fnv1a64(point_key.as_bytes());
    h = splitmix64(h);
    h ^= replicate as u64;
    // Keep seeds below 2^63 so that they survive any TOML/JSON integer reader.
    splitmix64(h) >> 1
}

/// Short hex digest of a text (FNV-1a, 64 bit).
pub fn short_hash(text: &str) -> String {
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values() {
        // Published FNV-1a test vectors.
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
        // SplitMix64 seeded with 0: first output of the reference generator.
        assert_eq!(splitmix64(0), 0xe220a8397b1dcdaf);
    }

    #[test]
    fn seeds_depend_on_each_input() {
        let s = run_seed(1, "agarose.concentration=1.5", 0);
        assert_ne!(s, run_seed(2, "agarose.concentration=1.5", 0));
        assert_ne!(s, run_seed(1, "agarose.concentration=2.0", 0));
        assert_ne!(s, run_seed(1, "agarose.concentration=1.5", 1));
        assert_eq!(s, run_seed(1, "agarose.concentration=1.5", 0));
        assert!(s < 1 << 63);
    }
}
