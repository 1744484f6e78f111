//! The connectors' force along the face, tick by tick: the largest |f_c| of each tick goes into
//! a fixed histogram (for its 99th percentile over the run) and is held against the rating.
//!
//! Exact percentiles would keep one number per tick (1.8 M ticks, 14 MB, on the `longwall`
//! preset) and sort them at the end; the histogram keeps one bucket per distinct bin hit
//! (a few thousand at most) and costs one ordered-map update per tick.

use std::collections::BTreeMap;

/// Mantissa bits a histogram key keeps: a bucket is [m·2^e, (m + 2^−10)·2^e) with m ∈ [1, 2),
/// so its width is at most 2^−10 ≈ 0.098 % of any value in it.
const KEPT_MANTISSA_BITS: u32 = 10;
const KEY_SHIFT: u32 = 52 - KEPT_MANTISSA_BITS;

/// Counts of non-negative numbers in fixed bins: the bin of x is its float's exponent and top
/// 10 mantissa bits, so bins are ordered as the values are (the bits of a non-negative f64
/// sort as the number does) and their edges do not depend on the data. Each bin also keeps the
/// largest value it saw, which is what a percentile reports: a value that occurred, never below
/// the exact nearest-rank percentile and less than 2^−10 (0.098 %) above it; exact when the
/// values of that bin are all equal (0 among them).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PeakHistogram {
    /// Bin key → (count, largest value in the bin).
    bins: BTreeMap<u64, (u64, f64)>,
    count: u64,
}

impl PeakHistogram {
    /// Counts |x|; a NaN is not counted (no bin holds it).
    pub fn push(&mut self, x: f64) {
        if x.is_nan() {
            return;
        }
        let x = x.abs();
        let bin = self.bins.entry(x.to_bits() >> KEY_SHIFT).or_insert((0, x));
        bin.0 += 1;
        bin.1 = bin.1.max(x);
        self.count += 1;
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    /// The nearest-rank `p` quantile (0 < p ≤ 1): the bin holding the ⌈p·n⌉-th smallest value,
    /// reported as that bin's largest value (see the type's doc for the error); None if empty.
    pub fn quantile(&self, p: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let rank = ((p * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for &(n, largest) in self.bins.values() {
            seen += n;
            if seen >= rank {
                return Some(largest);
            }
        }
        // Unreachable: the counts sum to `count` ≥ rank.
        self.bins.values().next_back().map(|&(_, largest)| largest)
    }
}

/// What the face metrics keep of the connectors' force.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct ConnectorLoad {
    /// The largest |f_c| along the face, one per tick.
    pub(super) tick_peaks_n: PeakHistogram,
    /// Ticks on which some |f_c| was above the rated load.
    pub(super) ticks_above_rated: u64,
    /// Ticks on which some |f_c| was above the share of it a cooperating face may use.
    pub(super) ticks_above_share: u64,
}

impl ConnectorLoad {
    /// One tick whose largest |f_c| along the face was `peak_n`.
    pub(super) fn record(&mut self, peak_n: f64, rated_n: Option<f64>, share_n: Option<f64>) {
        self.tick_peaks_n.push(peak_n);
        if rated_n.is_some_and(|rated| peak_n > rated) {
            self.ticks_above_rated += 1;
        }
        if share_n.is_some_and(|share| peak_n > share) {
            self.ticks_above_share += 1;
        }
    }

    /// The 99th percentile over ticks of the tick's largest |f_c|, N (0 before any tick).
    pub(super) fn p99_n(&self) -> f64 {
        self.tick_peaks_n.quantile(0.99).unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p99_of_a_known_sequence_is_its_nearest_rank() {
        let mut h = PeakHistogram::default();
        // 1 ..= 1000 shuffled (a fixed stride through the residues): the order does not matter.
        for k in 0..1000u32 {
            h.push(f64::from((k * 379) % 1000 + 1));
        }
        assert_eq!(h.count(), 1000);
        // Integers up to 2^11 have no more than 11 significant bits: each has its own bin.
        assert_eq!(h.quantile(0.99), Some(990.0));
        assert_eq!(h.quantile(0.5), Some(500.0));
        assert_eq!(h.quantile(1.0), Some(1000.0));
        assert_eq!(h.quantile(1e-9), Some(1.0));
        assert_eq!(PeakHistogram::default().quantile(0.99), None);
    }

    #[test]
    fn the_histogram_errs_above_by_less_than_its_bin_width() {
        // Forces of MN with every digit: the values share bins, so the report is the bin's
        // largest, within 2^-10 of the exact nearest rank and never below it.
        let values: Vec<f64> = (0..10_000)
            .map(|k| 1e6 + 12_345.678 * f64::from((k * 7919) % 10_000))
            .collect();
        let mut h = PeakHistogram::default();
        values.iter().for_each(|&v| h.push(v));
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        let exact = sorted[9899];
        let got = h.quantile(0.99).expect("values");
        assert!(
            got >= exact && got < exact * (1.0 + 2f64.powi(-10)),
            "{got} vs {exact}"
        );
        // Zeros (a chain never locked) are exact, a NaN is not counted, signs do not matter.
        let mut z = PeakHistogram::default();
        (0..98).for_each(|_| z.push(0.0));
        z.push(f64::NAN);
        z.push(-5.0);
        z.push(7.0);
        assert_eq!(
            (z.count(), z.quantile(0.99), z.quantile(0.98)),
            (100, Some(5.0), Some(0.0))
        );
    }

    #[test]
    fn time_above_the_rating_and_its_share_counts_ticks_with_any_connector_above_them() {
        let mut c = ConnectorLoad::default();
        for peak in [0.0, 1.5e6, 2.0e6, 2.5e6, 3.0e6, 1.0e6] {
            c.record(peak, Some(2.0e6), Some(1.0e6));
        }
        // Strictly above: 2.0 MN on a 2.0 MN rating is at it, not above.
        assert_eq!(c.ticks_above_rated, 2);
        // Half the rating: 1.5, 2.0, 2.5 and 3.0 MN are above 1.0 MN, 1.0 MN itself is not.
        assert_eq!(c.ticks_above_share, 4);
        let mut unrated = ConnectorLoad::default();
        unrated.record(3.0e6, None, None);
        assert_eq!(
            (unrated.ticks_above_rated, unrated.ticks_above_share),
            (0, 0)
        );
    }
}
