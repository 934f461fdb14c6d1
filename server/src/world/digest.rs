//! The digest: one 64-bit word that changes with any part of the dynamic state.
//!
//! The hash is this project's own, fixed because the golden digests
//! (`server/tests/golden/`) and every record pin its output. It is not
//! FNV-1a, though it borrows FNV-1a's 64-bit offset basis and prime: each
//! 64-bit word `v` of the state is mixed in as `h = (h ^ v) · prime`, then
//! `h ^= h >> 29` (a multiply–xorshift round, one per word instead of
//! FNV-1a's one multiply per byte); a byte string is mixed in as its length
//! word, then byte by byte as in FNV-1a (`h = (h ^ byte) · prime`, no
//! shift). It tells two states apart; it is not meant to resist someone
//! crafting a collision.

use super::World;

impl World {
    /// A 64-bit hash (see the module's doc) of a canonical serialisation of
    /// the whole dynamic state: step count, seed, RNG position, every robot,
    /// every signal, every scan; with wheel slip on, its parameters and its
    /// RNG's position too.
    pub fn digest(&self) -> u64 {
        let mut h = StateHasher::new();
        self.write_state(&mut h);
        h.finish()
    }

    /// The serialisation [`World::digest`] hashes, word for word, in `out`
    /// (emptied first). It holds everything a step reads that a client can
    /// change, so two worlds of one scene whose words are equal take the
    /// same step, bit for bit.
    pub fn state_words(&self, out: &mut StateWords) {
        out.0.clear();
        self.write_state(out);
    }

    /// The canonical serialisation of the dynamic state, into `h`.
    fn write_state(&self, h: &mut impl StateSink) {
        h.u64(self.steps);
        h.u64(self.seed);
        h.u128(self.rng.get_word_pos());
        h.u64(self.robots.len() as u64);
        for r in &self.robots {
            for v in [r.pose.x, r.pose.y, r.pose.yaw] {
                h.f64(v);
            }
            for v in r
                .wheel_targets
                .iter()
                .chain(&r.wheel_speeds)
                .chain(&r.wheel_angles)
                .chain(&r.arm_targets)
            {
                h.f64(*v);
            }
            for v in [r.twist.vx, r.twist.vy, r.twist.omega] {
                h.f64(v);
            }
            h.u64(r.collisions);
            h.u64(r.in_contact as u64);
            match &r.scan {
                None => h.u64(0),
                Some(s) => {
                    h.u64(1);
                    h.u64(s.step);
                    h.f64(s.origin[0]);
                    h.f64(s.origin[1]);
                    h.f64(s.yaw);
                    for d in &s.ranges {
                        h.f64(*d);
                    }
                }
            }
        }
        h.u64(self.signals.ints().len() as u64);
        for (k, v) in self.signals.ints() {
            h.bytes(k.as_bytes());
            h.u64(*v as i64 as u64);
        }
        h.u64(self.signals.floats().len() as u64);
        for (k, v) in self.signals.floats() {
            h.bytes(k.as_bytes());
            h.f64(*v);
        }
        h.u64(self.signals.strings().len() as u64);
        for (k, v) in self.signals.strings() {
            h.bytes(k.as_bytes());
            h.bytes(v);
        }
        // Only with slip on, so that every digest without it stays as it was.
        if let Some(slip) = &self.slip {
            for (_, v) in slip.config().entries() {
                h.f64(v);
            }
            h.u128(slip.word_pos());
        }
    }
}

/// Where the canonical serialisation goes: 64-bit words and byte strings.
trait StateSink {
    fn u64(&mut self, v: u64);
    fn bytes(&mut self, b: &[u8]);
    fn u128(&mut self, v: u128) {
        self.u64(v as u64);
        self.u64((v >> 64) as u64);
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
}

/// The serialisation itself (see [`World::state_words`]): a byte string
/// becomes its length, then its bytes eight to a word.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StateWords(Vec<u64>);

impl StateSink for StateWords {
    fn u64(&mut self, v: u64) {
        self.0.push(v);
    }
    fn bytes(&mut self, b: &[u8]) {
        self.0.push(b.len() as u64);
        for chunk in b.chunks(8) {
            let mut word = [0; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.0.push(u64::from_le_bytes(word));
        }
    }
}

/// FNV-1a's 64-bit offset basis: the hasher's starting state.
const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a's 64-bit prime: the multiplier of every round.
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// The digest's hasher over 64-bit words and byte strings (module doc).
struct StateHasher(u64);

impl StateHasher {
    fn new() -> StateHasher {
        StateHasher(OFFSET_BASIS)
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

impl StateSink for StateHasher {
    /// The length as one word, then each byte: `h = (h ^ byte) · prime`.
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        for x in b {
            self.0 ^= *x as u64;
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }
    /// One word in one round, `h = (h ^ v) · prime; h ^= h >> 29`: eight
    /// times cheaper than hashing its bytes, and order-sensitive. The shift
    /// brings the product's high bits down: through multiplies alone, the
    /// low bits would depend on the low bits of the input only.
    fn u64(&mut self, v: u64) {
        self.0 ^= v;
        self.0 = self.0.wrapping_mul(PRIME);
        self.0 ^= self.0 >> 29;
    }
}
