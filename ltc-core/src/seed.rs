//! Seeding: one run seed derives every random stream (envs, policy sampling, minibatch shuffles), so the same seed
//! and thread count give the same run. Streams are named; a name and an index select an independent ChaCha stream.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The random generator used everywhere in ltc.
pub type SeedStream = ChaCha8Rng;

/// SplitMix64 finaliser: a bijective mix of 64 bits.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Derives the seed of stream `name`, instance `index`, from the run seed. Stable across platforms and releases:
/// it hashes the name's bytes with SplitMix64 (no `std` hasher, whose output may change).
pub fn derive_seed(run_seed: u64, name: &str, index: u64) -> u64 {
    let mut h = mix64(run_seed);
    for b in name.bytes() {
        h = mix64(h ^ u64::from(b));
    }
    mix64(h ^ mix64(index.wrapping_add(0x5851_F42D_4C95_7F2D)))
}

/// A generator for stream `name`, instance `index`, of the run seeded with `run_seed`.
pub fn rng_for(run_seed: u64, name: &str, index: u64) -> SeedStream {
    SeedStream::seed_from_u64(derive_seed(run_seed, name, index))
}

/// The exact position of a [`SeedStream`], for checkpoints: a stream restored from it continues with the very
/// numbers the saved one would have drawn next.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RngState {
    /// The 32-byte ChaCha key.
    pub seed: [u8; 32],
    /// The stream id.
    pub stream: u64,
    /// The word position, high 64 bits.
    pub word_pos_hi: u64,
    /// The word position, low 64 bits.
    pub word_pos_lo: u64,
}

impl RngState {
    /// The state of `rng`.
    pub fn of(rng: &SeedStream) -> Self {
        let pos = rng.get_word_pos();
        Self {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos_hi: (pos >> 64) as u64,
            word_pos_lo: pos as u64,
        }
    }

    /// A stream at this state.
    pub fn restore(&self) -> SeedStream {
        let mut rng = SeedStream::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos((u128::from(self.word_pos_hi) << 64) | u128::from(self.word_pos_lo));
        rng
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn a_restored_stream_continues_exactly() {
        let mut a = rng_for(3, "policy", 0);
        let _: [u32; 7] = std::array::from_fn(|_| a.next_u32());
        let mut b = RngState::of(&a).restore();
        let xa: Vec<u64> = (0..9).map(|_| a.next_u64()).collect();
        let xb: Vec<u64> = (0..9).map(|_| b.next_u64()).collect();
        assert_eq!(xa, xb);
        let mut c = rng_for(3, "policy", 0);
        assert_ne!(
            c.next_u64(),
            xa[0],
            "the restored stream is not at the start"
        );
    }

    #[test]
    fn streams_differ_by_name_index_and_seed() {
        let a = derive_seed(1, "env", 0);
        assert_ne!(a, derive_seed(1, "env", 1));
        assert_ne!(a, derive_seed(1, "policy", 0));
        assert_ne!(a, derive_seed(2, "env", 0));
        assert_eq!(a, derive_seed(1, "env", 0));
    }

    #[test]
    fn same_stream_same_numbers() {
        let mut x = rng_for(7, "shuffle", 3);
        let mut y = rng_for(7, "shuffle", 3);
        for _ in 0..100 {
            assert_eq!(x.next_u64(), y.next_u64());
        }
    }
}
