//! The seeded generator of jittered lattices and test vectors: SplitMix64 (Steele, Lea &
//! Flood 2014) from `rand_xoshiro`, with the uniform sample of `[-1, 1)` spm draws from it.

use rand_xoshiro::rand_core::{Rng, SeedableRng};

/// SplitMix64: a 64-bit generator with a one-word state.
///
/// Used to jitter lattices reproducibly (and so in store keys); the same seed gives the same
/// stream on every platform. The state is the seed itself (`rand_xoshiro`'s
/// `seed_from_u64` reads the seed's little-endian bytes back as the state word), so the
/// stream is that of the reference `splitmix64.c` seeded with `seed`; the tests pin its first
/// values.
#[derive(Clone, Debug)]
pub struct SplitMix64(rand_xoshiro::SplitMix64);

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(rand_xoshiro::SplitMix64::seed_from_u64(seed))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// A uniform sample of `[-1, 1)` with 53 random bits.
    pub fn next_symmetric(&mut self) -> f64 {
        let unit = (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        2.0 * unit - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_range() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        for _ in 0..1000 {
            let x = a.next_symmetric();
            assert_eq!(x, b.next_symmetric());
            assert!((-1.0..1.0).contains(&x));
        }
    }

    /// The first outputs of the generator spm used before `rand_xoshiro` (state = seed,
    /// state += 0x9E37_79B9_7F4A_7C15, then the two multiply-xorshift rounds): lattices
    /// jittered with a seed, and so store keys, depend on this stream.
    #[test]
    fn the_stream_is_the_one_lattices_were_jittered_with() {
        let pinned: [(u64, [u64; 4]); 3] = [
            (
                0,
                [
                    0xe220_a839_7b1d_cdaf,
                    0x6e78_9e6a_a1b9_65f4,
                    0x06c4_5d18_8009_454f,
                    0xf88b_b8a8_724c_81ec,
                ],
            ),
            (
                7,
                [
                    0x63cb_e1e4_5932_0dd7,
                    0x044c_3cd7_f43c_661c,
                    0xe698_4080_bab1_2a02,
                    0x953a_eb70_673e_29cb,
                ],
            ),
            (
                0x5eed,
                [
                    0x09f1_fd9d_03f0_a9b4,
                    0x5532_7416_1bbf_8475,
                    0x5d5b_ca46_96b3_43b3,
                    0x70d2_9b6c_7d22_528d,
                ],
            ),
        ];
        for (seed, values) in pinned {
            let mut g = SplitMix64::new(seed);
            for v in values {
                assert_eq!(g.next_u64(), v, "seed {seed}");
            }
        }
        let mut g = SplitMix64::new(7);
        for v in [
            -0.22034050321745702,
            -0.9664234109436878,
            0.8015213612137668,
        ] {
            assert_eq!(g.next_symmetric().to_bits(), f64::to_bits(v));
        }
    }
}
