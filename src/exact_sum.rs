//! Exactly rounded sums: the same bits whatever the order of the terms and
//! however they are split among threads or processes.
//!
//! A floating-point sum depends on the order it is formed in. [`ExactSum`]
//! keeps the sum exactly, as a fixed-point integer that spans every `f64`
//! (2⁻¹⁰⁷⁴ up to 2¹⁰²⁴) in 32-bit limbs held in 64-bit words, and rounds once,
//! at the end, to the nearest `f64` (ties to even). Any order of addition,
//! any split into partial sums and any order of merging them give the same
//! bits; partial sums merge limb by limb, in integer arithmetic, which is
//! what a reduction across processes sends.

/// Bits a limb holds once carries are propagated.
const LIMB_BITS: u32 = 32;
/// Limbs: bit 0 is 2⁻¹⁰⁷⁴ and the largest finite `f64` ends at bit 2097,
/// in limb 65; one more takes the carries of sums beyond the `f64` range.
const LIMBS: usize = 67;
/// Additions of at most 2³² in magnitude each that a limb takes before
/// carries must be propagated (an `i64` holds 2⁶³).
const ADDS_BEFORE_CARRY: u32 = 1 << 30;

/// An exact sum of `f64` terms (see the module).
#[derive(Clone, Debug)]
pub struct ExactSum {
    limb: [i64; LIMBS],
    adds: u32,
    nan: bool,
    pos_inf: bool,
    neg_inf: bool,
}

impl Default for ExactSum {
    fn default() -> Self {
        Self { limb: [0; LIMBS], adds: 0, nan: false, pos_inf: false, neg_inf: false }
    }
}

impl ExactSum {
    /// An empty sum (zero).
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a term.
    #[inline]
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.nan |= x.is_nan();
            self.pos_inf |= x == f64::INFINITY;
            self.neg_inf |= x == f64::NEG_INFINITY;
            return;
        }
        if x == 0.0 {
            return;
        }
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as u32;
        let frac = bits & ((1 << 52) - 1);
        // |x| = m · 2^(k − 1074): k is the bit of the mantissa's last digit.
        let (m, k) = if exp == 0 { (frac, 0) } else { (frac | (1 << 52), exp - 1) };
        let (i, s) = ((k / LIMB_BITS) as usize, k % LIMB_BITS);
        let wide = (m as u128) << s;
        let sign = if bits >> 63 == 1 { -1 } else { 1 };
        for j in 0..3 {
            self.limb[i + j] += sign * ((wide >> (LIMB_BITS * j as u32)) as i64 & 0xffff_ffff);
        }
        self.adds += 1;
        if self.adds == ADDS_BEFORE_CARRY {
            carry(&mut self.limb);
            self.adds = 1;
        }
    }

    /// Add another sum's terms.
    pub fn merge(&mut self, other: &ExactSum) {
        let mut o = other.limb;
        carry(&mut o);
        carry(&mut self.limb);
        for (a, b) in self.limb.iter_mut().zip(o) {
            *a += b;
        }
        self.adds = 2;
        self.nan |= other.nan;
        self.pos_inf |= other.pos_inf;
        self.neg_inf |= other.neg_inf;
    }

    /// The sum rounded to the nearest `f64` (ties to even): infinite beyond
    /// the `f64` range or when an infinite term was added, NaN with a NaN
    /// term or infinite terms of both signs.
    pub fn value(&self) -> f64 {
        if self.nan || (self.pos_inf && self.neg_inf) {
            return f64::NAN;
        }
        if self.pos_inf {
            return f64::INFINITY;
        }
        if self.neg_inf {
            return f64::NEG_INFINITY;
        }
        let mut l = self.limb;
        carry(&mut l);
        let negative = l[LIMBS - 1] < 0;
        if negative {
            l.iter_mut().for_each(|x| *x = -*x);
            carry(&mut l);
        }
        let sign = if negative { -1.0 } else { 1.0 };
        // Every limb now lies in [0, 2³²) but the last, which is ≥ 0.
        let Some(t) = (0..LIMBS).rev().find(|&j| l[j] != 0) else { return 0.0 };
        if t >= LIMBS - 1 {
            return sign * f64::INFINITY;
        }
        let t = t.max(2);
        let top = ((l[t] as u128) << 64) | ((l[t - 1] as u128) << 32) | l[t - 2] as u128;
        let sticky = l[..t - 2].iter().any(|&x| x != 0);
        // top's bit 0 is 2^(32(t − 2) − 1074); its leading bit is 2^lead.
        let bits = 128 - top.leading_zeros() as i64;
        let lead = LIMB_BITS as i64 * (t as i64 - 2) - 1074 + bits - 1;
        if lead < -1022 {
            // Subnormal: a multiple of 2⁻¹⁰⁷⁴ below 2⁻¹⁰²², exactly representable.
            return sign * f64::from_bits(top as u64);
        }
        let shift = bits - 53;
        let mut mantissa = if shift > 0 { (top >> shift) as u64 } else { (top << -shift) as u64 };
        let mut lead = lead;
        if shift > 0 {
            let rest = top & ((1u128 << shift) - 1);
            let half = 1u128 << (shift - 1);
            if rest > half || (rest == half && (sticky || mantissa & 1 == 1)) {
                mantissa += 1;
                if mantissa == 1 << 53 {
                    mantissa >>= 1;
                    lead += 1;
                }
            }
        }
        if lead > 1023 {
            return sign * f64::INFINITY;
        }
        sign * f64::from_bits((((lead + 1023) as u64) << 52) | (mantissa & ((1 << 52) - 1)))
    }
}

/// Propagate carries: every limb but the last into [0, 2³²), the last signed.
fn carry(l: &mut [i64; LIMBS]) {
    for j in 0..LIMBS - 1 {
        let c = l[j] >> LIMB_BITS;
        l[j] -= c << LIMB_BITS;
        l[j + 1] += c;
    }
}

impl std::iter::FromIterator<f64> for ExactSum {
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> Self {
        let mut s = Self::new();
        iter.into_iter().for_each(|x| s.add(x));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(xs: &[f64]) -> f64 {
        xs.iter().copied().collect::<ExactSum>().value()
    }

    /// What plain addition loses, the exact sum keeps.
    #[test]
    fn cancellation_and_ties_are_exact() {
        assert_eq!(sum(&[1e16, 1.0, -1e16]), 1.0);
        assert_eq!(sum(&[1e300, 1e-300, -1e300]), 1e-300);
        let ulp = f64::EPSILON;
        // Half an ulp of 1: a tie, to even (down); a hair more rounds up.
        assert_eq!(sum(&[1.0, 0.5 * ulp]), 1.0);
        assert_eq!(sum(&[1.0, 0.5 * ulp, ulp * ulp]), 1.0 + ulp);
        assert_eq!(sum(&[1.0 + ulp, 0.5 * ulp]), 1.0 + 2.0 * ulp);
        assert_eq!(sum(&[-0.1, -0.2]), -0.1 - 0.2);
        // Ten times the f64 nearest 0.1 is 1 + 5.6e-17, nearest to 1; added
        // one by one it falls short.
        assert_eq!(sum(&[0.1; 10]), 1.0);
        assert_ne!([0.1f64; 10].iter().sum::<f64>(), 1.0);
    }

    /// Subnormals, overflow and the special values.
    #[test]
    fn the_ends_of_the_range() {
        let tiny = f64::from_bits(1);
        assert_eq!(sum(&[tiny, tiny, tiny]), f64::from_bits(3));
        assert_eq!(sum(&[f64::MIN_POSITIVE, -tiny]), f64::from_bits(f64::MIN_POSITIVE.to_bits() - 1));
        assert_eq!(sum(&[f64::MAX, f64::MAX]), f64::INFINITY);
        assert_eq!(sum(&[f64::MAX, f64::MAX, -f64::MAX]), f64::MAX);
        assert_eq!(sum(&[-f64::MAX, -f64::MAX]), f64::NEG_INFINITY);
        assert!(sum(&[1.0, f64::NAN]).is_nan());
        assert!(sum(&[f64::INFINITY, f64::NEG_INFINITY]).is_nan());
        assert_eq!(sum(&[f64::INFINITY, -1.0]), f64::INFINITY);
        assert_eq!(sum(&[]), 0.0);
        assert_eq!(sum(&[2.5, -2.5]), 0.0);
    }

    /// Terms of every size in any order, and split into partial sums merged
    /// in any order, give the same bits, and they are the correctly rounded
    /// sum: the same as a sum in 128-bit fixed point where that is exact.
    #[test]
    fn any_order_and_any_split_give_the_same_bits() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let xs: Vec<f64> = (0..20_000)
            .map(|_| {
                let r = next();
                let m = (r >> 11) as f64 / (1u64 << 53) as f64;
                let e = (r % 40) as i32 - 30;
                if r & (1 << 10) == 0 { m * 2f64.powi(e) } else { -m * 2f64.powi(e) }
            })
            .collect();
        let want = sum(&xs);
        let mut ys = xs.clone();
        for i in (1..ys.len()).rev() {
            ys.swap(i, (next() % (i as u64 + 1)) as usize);
        }
        assert_eq!(sum(&ys).to_bits(), want.to_bits());
        let mut parts: Vec<ExactSum> = ys.chunks(777).map(|c| c.iter().copied().collect()).collect();
        parts.reverse();
        let mut merged = ExactSum::new();
        for p in &parts {
            merged.merge(p);
        }
        assert_eq!(merged.value().to_bits(), want.to_bits());
        // Every term is a multiple of 2⁻⁸³ below 2¹⁰: an i128 in units of
        // 2⁻⁸³ holds the exact sum, and its conversion rounds once.
        let exact: i128 = xs.iter().map(|&x| (x * 2f64.powi(83)) as i128).sum();
        assert_eq!(want.to_bits(), (exact as f64 * 2f64.powi(-83)).to_bits());
    }
}
