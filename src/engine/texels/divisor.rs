//! Division by a number fixed for millions of uses (a texture's width, the solve grid's step) as
//! one multiplication: per-texel passes that split a texel index into column and row spent more
//! time in the division than in everything else they did.

/// An exact divisor of 32-bit numbers.
#[derive(Clone, Copy, Debug)]
pub struct Divisor {
    d: u32,
    /// `⌊2⁶⁴ / d⌋ + 1`: for n < 2³², `⌊n · m / 2⁶⁴⌋ = ⌊n / d⌋` (the error n·(m − 2⁶⁴/d)/2⁶⁴
    /// stays below 2⁻³², less than the fraction n/d can be short of the next integer).
    m: u64,
}

impl Divisor {
    /// A divisor of `d`, at least 1.
    pub fn new(d: u32) -> Self {
        let d = d.max(1);
        Self {
            d,
            m: u64::MAX / u64::from(d) + 1,
        }
    }

    /// The divisor.
    pub fn get(self) -> u32 {
        self.d
    }

    /// `(n / d, n % d)`.
    #[inline]
    pub fn div_rem(self, n: u32) -> (u32, u32) {
        let q = if self.d == 1 {
            n
        } else {
            ((u128::from(n) * u128::from(self.m)) >> 64) as u32
        };
        (q, n - q * self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_integer_division() {
        let widths = [
            1,
            2,
            3,
            7,
            255,
            256,
            1000,
            1024,
            4095,
            4096,
            65_535,
            65_536,
            1 << 31,
        ];
        let edge = [
            0,
            1,
            2,
            4095,
            4096,
            4097,
            1 << 24,
            (1 << 31) - 1,
            u32::MAX - 1,
            u32::MAX,
        ];
        for &d in widths.iter().chain(&[u32::MAX, u32::MAX - 1]) {
            let div = Divisor::new(d);
            let check = |n: u32| assert_eq!(div.div_rem(n), (n / d, n % d), "{n} / {d}");
            edge.iter().for_each(|&n| check(n));
            (0..20_000u32).for_each(|k| check(k.wrapping_mul(2_654_435_761)));
            // Around multiples of d, where a rounding error would show.
            (1..2000u32).filter_map(|q| q.checked_mul(d)).for_each(|n| {
                check(n);
                check(n - 1);
                check(n.saturating_add(1));
            });
        }
    }
}
