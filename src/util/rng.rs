//! A small seeded random number generator (SplitMix64) whose output is fixed by this file alone.
//!
//! simgrasp promises "same seed, same bits" across machines, thread counts and dependency upgrades,
//! so its random choices (fold shuffles, augmentation, perturbations, synth draws, depth noise) come
//! from here rather than from a crate whose stream may change between versions, and every derived
//! seed from [`substream`] / [`derive_seed`] (the one derivation, its constants in one place).

/// SplitMix64 (Steele, Lea and Flood 2014): 64 bits of state, passes BigCrush, trivially seekable.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose whole stream is determined by `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform integer in `0..bound` (Lemire's multiply-shift with rejection, so no modulo bias).
    /// `bound` must be non-zero.
    pub fn below(&mut self, bound: u64) -> u64 {
        assert!(bound > 0, "SplitMix64::below needs a non-zero bound");
        let threshold = bound.wrapping_neg() % bound;
        loop {
            let product = u128::from(self.next_u64()) * u128::from(bound);
            if (product as u64) >= threshold {
                return (product >> 64) as u64;
            }
        }
    }

    /// A uniform f64 in [0, 1) with 53 random bits.
    pub fn unit_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normal deviates, both halves of one Box-Muller draw from two
    /// uniforms u1 = 1 - [`Self::unit_f64`] (in (0, 1], so its logarithm is finite) and u2:
    /// sqrt(-2 ln u1) (cos 2 pi u2, sin 2 pi u2).
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let u1 = 1.0 - self.unit_f64();
        let u2 = self.unit_f64();
        let r = (-2.0 * u1.ln()).sqrt();
        let (sin, cos) = (std::f64::consts::TAU * u2).sin_cos();
        (r * cos, r * sin)
    }

    /// One standard normal deviate: the first of [`Self::normal_pair`] (two uniforms drawn).
    pub fn normal(&mut self) -> f64 {
        self.normal_pair().0
    }

    /// Fisher-Yates shuffle in place.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            items.swap(i, j);
        }
    }
}

/// The odd multipliers [`substream`] spreads each part of a seed's path with, one per position (the
/// golden ratio's 64 bits, then two more from the same family), so (a, b) and (b, a) differ.
pub const PART_MULTIPLIERS: [u64; 3] = [
    0x9E37_79B9_7F4A_7C15,
    0xA24B_AED4_963E_E407,
    0x9FB2_1C65_1E98_DF25,
];

/// Tags XORed into a seed to give a use of it its own stream, written here so no two uses collide.
pub mod tags {
    /// The candidates of a synth draw, from the draw's seed.
    pub const SYNTH_CANDIDATES: u64 = 0x005E_EDCA_4D1D_A7E5;
    /// The candidates of a ceiling trial, from the trial's seed.
    pub const CEILING_CANDIDATES: u64 = 0xCE11_1A9E_5EA2_C4E5;
    /// A generated object library's draws, from its seed (`simgrasp objects`).
    pub const GENERATED_OBJECTS: u64 = 0x0B1E_C75E_ED5A_A1E5;
    /// A benchmark scenario's rounds, from the bench seed (`simgrasp bench`).
    pub const SCENARIO_ROUNDS: u64 = 0x5CE4_A410_0C1E_A405;
    /// The sensor models' noise on a synth image or a trial's input, from its seed.
    pub const SENSOR: u64 = 0x5E45_0A4D_0153_E5A1;
    /// A synth draw's domain randomisation (lights, surfaces, camera, sensor noise), from the
    /// draw's seed.
    pub const DOMAIN: u64 = 0xD0A1_4A4D_0A11_5ED5;
}

/// The generator of the sub-stream of `seed` at `path`: SplitMix64 from `seed` XOR each `path[k]`
/// times [`PART_MULTIPLIERS`]`[k]` (at most three parts; a zero part adds nothing). Every seeded
/// sub-stream in simgrasp comes from here or [`derive_seed`]: a trial's (from the batch seed, its
/// scene's name and index), a synth draw's (seed, image id, draw), a training step's (seed, epoch,
/// item), a pixel's depth noise (seed, pixel index).
pub fn substream(seed: u64, path: &[u64]) -> SplitMix64 {
    assert!(
        path.len() <= PART_MULTIPLIERS.len(),
        "a seed path has at most 3 parts"
    );
    let mixed = path
        .iter()
        .zip(PART_MULTIPLIERS)
        .fold(seed, |acc, (&part, k)| acc ^ part.wrapping_mul(k));
    SplitMix64::new(mixed)
}

/// The first output of [`substream`]: a seed for `path` under `seed`.
pub fn derive_seed(seed: u64, path: &[u64]) -> u64 {
    substream(seed, path).next_u64()
}

/// FNV-1a (64-bit) of `bytes`: how names and file lists become numbers in seeds and fingerprints.
pub fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes.into_iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values computed outside Rust (a Python SplitMix64 and FNV-1a) from the formulas the call
    /// sites used before they shared this module: training steps (0, epoch + 1, item + 1), depth
    /// noise (pixel index), a checkpoint's dataset fingerprint.
    #[test]
    fn derivations_match_the_recorded_values() {
        assert_eq!(derive_seed(0, &[0, 1, 1]), 9796880336424942294);
        assert_eq!(derive_seed(7, &[0, 4, 6]), 3386586595793247175);
        assert_eq!(
            derive_seed(0, &[0, 3, u64::MAX.wrapping_add(1)]),
            18411199537684901971
        );
        assert_eq!(substream(0, &[0]).next_u64(), 16294208416658607535);
        assert_eq!(substream(7, &[12345]).next_u64(), 7930792050543129742);
        assert_eq!(substream(1, &[307199]).next_u64(), 7980379475417176771);
        assert_eq!(fnv1a(*b"pcd0100\npcd0101\n"), 0xce25_dda1_a0e9_bf14);
    }

    #[test]
    fn matches_the_reference_stream() {
        // First outputs of the reference C implementation for seed 1234567.
        let mut rng = SplitMix64::new(1234567);
        let expected = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for value in expected {
            assert_eq!(rng.next_u64(), value);
        }
    }

    #[test]
    fn below_stays_in_range_and_covers_it() {
        let mut rng = SplitMix64::new(7);
        let mut seen = [0usize; 5];
        for _ in 0..5000 {
            let v = rng.below(5) as usize;
            seen[v] += 1;
        }
        for count in seen {
            assert!((800..1200).contains(&count), "{seen:?}");
        }
    }

    #[test]
    fn shuffle_is_a_permutation_and_seeded() {
        let mut a: Vec<u32> = (0..100).collect();
        let mut b = a.clone();
        SplitMix64::new(3).shuffle(&mut a);
        SplitMix64::new(3).shuffle(&mut b);
        assert_eq!(a, b);
        assert_ne!(a, (0..100).collect::<Vec<_>>());
        let mut sorted = a.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..100).collect::<Vec<_>>());
    }

    #[test]
    fn normal_deviates_are_box_muller_of_two_uniforms() {
        let mut a = SplitMix64::new(5);
        let mut b = a.clone();
        for _ in 0..100 {
            let (u1, u2) = (1.0 - b.unit_f64(), b.unit_f64());
            let r = (-2.0 * u1.ln()).sqrt();
            let angle = 2.0 * std::f64::consts::PI * u2;
            let (n0, n1) = a.normal_pair();
            assert!((n0 - r * angle.cos()).abs() < 1e-12);
            assert!((n1 - r * angle.sin()).abs() < 1e-12);
        }
        // 20,000 draws: mean 0 and variance 1 within 4 standard errors (0.028 and 0.04).
        let draws: Vec<f64> = (0..20_000).map(|_| a.normal()).collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / draws.len() as f64;
        assert!(mean.abs() < 0.028, "mean {mean}");
        assert!((var - 1.0).abs() < 0.04, "variance {var}");
    }

    #[test]
    fn unit_f64_is_the_top_53_bits_of_the_next_word() {
        // The value is the next u64's top 53 bits over 2^53: derived from a second generator with
        // the same seed, and its mean over many draws near 1/2 (standard error 0.29 / sqrt(n)).
        let (mut a, mut b) = (SplitMix64::new(11), SplitMix64::new(11));
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = a.unit_f64();
            assert_eq!(x, (b.next_u64() >> 11) as f64 / 9_007_199_254_740_992.0);
            sum += x;
        }
        let mean = sum / f64::from(n);
        assert!(
            (mean - 0.5).abs() < 5.0 * 0.2887 / f64::from(n).sqrt(),
            "{mean}"
        );
    }
}
