//! What the tests share (the unit tests, and the integration tests by `#[path]`):
//! deterministic pseudo-random numbers.

/// Knuth's 64-bit linear congruential generator (MMIX): the same numbers on every machine,
/// without an RNG crate.
pub(crate) struct Lcg(pub u64);

impl Lcg {
    /// The next state.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// A number in [-0.5, 0.5), from the state's top 53 bits.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}
