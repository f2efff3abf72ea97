//! Exact order statistics of a stream's per-sample values (its sample periods, the still
//! detector's moving variances, an axis of its readings) without a copy of them: a radix
//! selection in passes over the values, each pass counting them in a fixed histogram.
//!
//! A copy would be 8 bytes a sample (a quarter of the samples' own 32) for as long as the
//! selection runs; the histograms here are a fixed 0.5 MB a rank, and each pass is a
//! sequential scan. Short sequences are copied (at most a constant 16 MB).

/// Bits of a key a pass sorts by.
const BITS: u32 = 16;
const BUCKETS: usize = 1 << BITS;

/// Below this many values (16 MB of them) they are copied and selected in place: a
/// constant's worth of memory, and faster there than the passes (measured: 6 % of a
/// `calibrate` of a 3-hour log at 1e6 samples a stream, with the passes from 2^16 on).
const COPY_BELOW: usize = 1 << 21;

/// The period at each rank of `ranks` (0-based, each below `t.len() - 1`): what a sort of
/// all the periods `t[i + 1] - t[i]` would put at those places. `t` has at least two stamps.
pub(crate) fn period_ranks<const K: usize>(t: &[i64], ranks: [usize; K]) -> [i64; K] {
    period_ranks_from(t, ranks, COPY_BELOW)
}

/// [`period_ranks`], copying the periods below `copy_below` of them.
fn period_ranks_from<const K: usize>(t: &[i64], ranks: [usize; K], copy_below: usize) -> [i64; K] {
    let key = |p: i64| (p as u64) ^ (1 << 63);
    key_ranks(
        || t.windows(2).map(|w| key(w[1] - w[0])),
        t.len() - 1,
        ranks,
        copy_below,
    )
    .map(|k| (k ^ (1 << 63)) as i64)
}

/// The value at each rank of `ranks` among the `n` values `values()` gives, ordered as
/// [`f64::total_cmp`] orders them: what `select_nth_unstable_by(k, f64::total_cmp)` on a
/// copy would give, to the bit.
pub(crate) fn f64_ranks<I: Iterator<Item = f64>, const K: usize>(
    values: impl Fn() -> I,
    n: usize,
    ranks: [usize; K],
) -> [f64; K] {
    f64_ranks_from(values, n, ranks, COPY_BELOW)
}

/// [`f64_ranks`], copying the values below `copy_below` of them.
fn f64_ranks_from<I: Iterator<Item = f64>, const K: usize>(
    values: impl Fn() -> I,
    n: usize,
    ranks: [usize; K],
    copy_below: usize,
) -> [f64; K] {
    // The bits as an unsigned key in the total order: negatives reversed below positives.
    let key = |x: f64| {
        let b = x.to_bits();
        if b >> 63 == 1 { !b } else { b ^ (1 << 63) }
    };
    let value = |k: u64| f64::from_bits(if k >> 63 == 1 { k ^ (1 << 63) } else { !k });
    key_ranks(|| values().map(key), n, ranks, copy_below).map(value)
}

/// The key at each rank of `ranks` (each below `n`) among the `n` keys `keys()` gives
/// (every call the same keys): what a sort of them would put at those places; below
/// `copy_below` keys, by a copy selected in place.
fn key_ranks<I: Iterator<Item = u64>, const K: usize>(
    keys: impl Fn() -> I,
    n: usize,
    ranks: [usize; K],
    copy_below: usize,
) -> [u64; K] {
    debug_assert!(ranks.iter().all(|&k| k < n));
    if n < copy_below {
        let mut all: Vec<u64> = keys().collect();
        return ranks.map(|k| *all.select_nth_unstable(k).1);
    }
    let (lo, hi) = keys().fold((u64::MAX, 0), |(lo, hi), k| (lo.min(k), hi.max(k)));
    // Each rank narrows its own prefix of the bits of `key - lo`, up to BITS at a time, from
    // the top: the bits at and above `above` are the prefix, those from `shift` up to it
    // the bucket.
    let mut above = u64::BITS - (hi - lo).leading_zeros();
    let mut shift = above.saturating_sub(BITS);
    let mut prefix = [0u64; K];
    let mut rank = ranks;
    let mut counts = vec![vec![0usize; BUCKETS]; K];
    loop {
        let mask = (1u64 << (above - shift)) - 1;
        for c in counts.iter_mut() {
            c.fill(0);
        }
        for k in keys() {
            let o = k - lo;
            let high = o.checked_shr(above).unwrap_or(0);
            let bucket = ((o >> shift) & mask) as usize;
            for (c, &pre) in counts.iter_mut().zip(&prefix) {
                if high == pre {
                    c[bucket] += 1;
                }
            }
        }
        for ((c, pre), r) in counts.iter().zip(prefix.iter_mut()).zip(rank.iter_mut()) {
            let mut before = 0;
            let mut bucket = 0;
            for (b, &count) in c.iter().enumerate() {
                if before + count > *r {
                    bucket = b;
                    break;
                }
                before += count;
            }
            *r -= before;
            *pre = (*pre << (above - shift)) | bucket as u64;
        }
        if shift == 0 {
            return prefix.map(|o| lo + o);
        }
        above = shift;
        shift = shift.saturating_sub(BITS);
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::{f64_ranks, f64_ranks_from, period_ranks, period_ranks_from};

    /// What a full sort of the periods puts at `k`.
    fn sorted_at(t: &[i64], k: usize) -> i64 {
        let mut dt: Vec<i64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        dt.sort_unstable();
        dt[k]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Periods with jitter, repeated values, gaps of hours, steps backwards and the
        /// widest span an i64 allows: the order statistics of a full sort, by the passes
        /// (and by the copy).
        #[test]
        fn period_ranks_are_those_of_the_sorted_periods(
            n in 4usize..5_000,
            period in 1i64..100_000_000,
            jitter in 0i64..1_000_000,
            seed in any::<u64>(),
            outliers in proptest::collection::vec((0usize..3, -3_600_000_000_000i64..3_600_000_000_000_000), 0..4),
            extreme in any::<bool>(),
        ) {
            let mut lcg = crate::testing::Lcg(seed | 1);
            let mut t = Vec::with_capacity(n);
            let mut now = 0i64;
            for _ in 0..n {
                let s = lcg.next_u64();
                now += period + ((s >> 33) as i64 % (jitter + 1));
                t.push(now);
            }
            for (i, jump) in outliers {
                for v in &mut t[i + 1..] {
                    *v += jump;
                }
            }
            if extreme {
                // The smallest and the largest period an i64 difference can be.
                t[0] = i64::MIN / 2;
                t[2] = i64::MAX / 2;
            }
            let m = t.len() - 1;
            let ranks = [0, m / 4, m / 2, (3 * m) / 4, m - 1];
            let passes = period_ranks_from(&t, ranks, 0);
            let copied = period_ranks(&t, ranks);
            for ((k, p), c) in ranks.iter().zip(passes).zip(copied) {
                let want = sorted_at(&t, *k);
                prop_assert_eq!(p, want, "rank {}", k);
                prop_assert_eq!(c, want, "rank {}", k);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Values of either sign, zeros of both signs, infinities, NaN and values that
        /// differ in their last bit: the element `select_nth_unstable_by(k, total_cmp)`
        /// of a copy gives, to the bit.
        #[test]
        fn f64_ranks_are_those_of_the_total_order(
            n in prop::sample::select(vec![5usize, 1000, 4099]),
            seed in any::<u64>(),
            scale in prop::sample::select(vec![1e-9, 1.0, 1e300]),
        ) {
            let mut lcg = crate::testing::Lcg(seed | 1);
            let special = [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1.0, 1.0 + f64::EPSILON];
            let v: Vec<f64> = (0..n)
                .map(|i| {
                    let s = lcg.next_u64();
                    if i % 97 == 0 {
                        special[(s >> 40) as usize % special.len()]
                    } else {
                        ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.3) * scale
                    }
                })
                .collect();
            let ranks = [0, n / 3, n / 2, n - 1];
            let passes = f64_ranks_from(|| v.iter().copied(), n, ranks, 0);
            let copied = f64_ranks(|| v.iter().copied(), n, ranks);
            for ((k, p), c) in ranks.iter().zip(passes).zip(copied) {
                let mut copy = v.clone();
                let want = *copy.select_nth_unstable_by(*k, f64::total_cmp).1;
                prop_assert_eq!(p.to_bits(), want.to_bits(), "rank {}", k);
                prop_assert_eq!(c.to_bits(), want.to_bits(), "rank {}", k);
            }
        }
    }

    /// Every period the same, and two values only: the histogram's edge cases.
    #[test]
    fn constant_and_two_valued_periods() {
        let t: Vec<i64> = (0..1000).map(|i| i * 10_000_000).collect();
        assert_eq!(period_ranks_from(&t, [0, 499, 998], 0), [10_000_000; 3]);
        let t: Vec<i64> = (0..1001i64).map(|i| i * 10 + i / 2).collect();
        let m = t.len() - 1;
        for k in [0, m / 2 - 1, m / 2, m / 2 + 1, m - 1] {
            assert_eq!(period_ranks_from(&t, [k], 0), [sorted_at(&t, k)], "{k}");
        }
        // Two stamps: one period.
        assert_eq!(period_ranks_from(&[5, 17], [0], 0), [12]);
    }
}
