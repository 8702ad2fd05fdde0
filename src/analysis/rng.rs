//! The campaigns' random numbers: Philox4x32-10 (Salmon, Moraes, Dror and Shaw, "Parallel
//! random numbers: as easy as 1, 2, 3", SC 2011), a counter-based generator: block `n` is a
//! keyed bijection of the counter `n`, so any draw of any run is computed directly, with no
//! stream to seed or skip through.
//!
//! Layout: the key is the campaign's seed (64 bits); the 128-bit counter is
//! `[run (low 32), run (high 32), draw index, parameter]`, the parameter being [`param_id`] of
//! its canonical name. A run's draws of one parameter are therefore a function of (seed,
//! parameter, run index) alone: not of the threads, the sharding, the other parameters, or (in a
//! reliability campaign) the nominal DV.
//!
//! Written out here (about twenty lines, checked against the Random123 known-answer vectors)
//! because no maintained Rust crate provides it.

use rand::RngCore;
use sha2::{Digest, Sha256};

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

/// One Philox4x32-10 block: the 4 words of counter `ctr` under key `key`.
#[inline]
pub fn philox4x32_10(mut ctr: [u32; 4], mut key: [u32; 2]) -> [u32; 4] {
    for round in 0..10 {
        if round > 0 {
            key[0] = key[0].wrapping_add(W0);
            key[1] = key[1].wrapping_add(W1);
        }
        let p0 = u64::from(M0) * u64::from(ctr[0]);
        let p1 = u64::from(M1) * u64::from(ctr[2]);
        ctr = [
            ((p1 >> 32) as u32) ^ ctr[1] ^ key[0],
            p1 as u32,
            ((p0 >> 32) as u32) ^ ctr[3] ^ key[1],
            p0 as u32,
        ];
    }
    ctr
}

/// The counter word naming a parameter: the first 4 bytes (little-endian) of the SHA-256 of
/// `nosecap dispersion: ` followed by its canonical name.
pub fn param_id(canonical_name: &str) -> u32 {
    let digest = Sha256::digest(format!("nosecap dispersion: {canonical_name}"));
    u32::from_le_bytes([digest[0], digest[1], digest[2], digest[3]])
}

/// The draws of one parameter in one run: a generator over blocks 0, 1, 2, ... of its
/// counter, two 64-bit words per block.
#[derive(Debug, Clone)]
pub struct Draws {
    key: [u32; 2],
    run: u64,
    param: u32,
    block: u32,
    words: [u64; 2],
    next: usize,
}

impl Draws {
    pub fn new(seed: u64, param: u32, run: u64) -> Self {
        Self {
            key: [seed as u32, (seed >> 32) as u32],
            run,
            param,
            block: 0,
            words: [0; 2],
            next: 2,
        }
    }
}

impl RngCore for Draws {
    fn next_u32(&mut self) -> u32 {
        self.next_u64() as u32
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        if self.next == 2 {
            let b = philox4x32_10(
                [
                    self.run as u32,
                    (self.run >> 32) as u32,
                    self.block,
                    self.param,
                ],
                self.key,
            );
            self.block = self.block.wrapping_add(1);
            self.words = [
                u64::from(b[0]) | u64::from(b[1]) << 32,
                u64::from(b[2]) | u64::from(b[3]) << 32,
            ];
            self.next = 0;
        }
        let w = self.words[self.next];
        self.next += 1;
        w
    }

    fn fill_bytes(&mut self, dst: &mut [u8]) {
        for chunk in dst.chunks_mut(8) {
            let w = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&w[..chunk.len()]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random123's published known-answer vectors (its tests/kat_vectors, philox4x32 10).
    #[test]
    fn known_answers() {
        assert_eq!(
            philox4x32_10([0; 4], [0; 2]),
            [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]
        );
        assert_eq!(
            philox4x32_10([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd]
        );
        assert_eq!(
            philox4x32_10(
                [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
                [0xa4093822, 0x299f31d0]
            ),
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1]
        );
    }

    #[test]
    fn draws_are_the_blocks_of_their_counter() {
        let mut d = Draws::new(0x1234_5678_9abc_def0, 7, (3 << 32) | 5);
        let b0 = philox4x32_10([5, 3, 0, 7], [0x9abc_def0, 0x1234_5678]);
        let b1 = philox4x32_10([5, 3, 1, 7], [0x9abc_def0, 0x1234_5678]);
        assert_eq!(d.next_u64(), u64::from(b0[0]) | u64::from(b0[1]) << 32);
        assert_eq!(d.next_u64(), u64::from(b0[2]) | u64::from(b0[3]) << 32);
        assert_eq!(d.next_u64(), u64::from(b1[0]) | u64::from(b1[1]) << 32);
    }
}
