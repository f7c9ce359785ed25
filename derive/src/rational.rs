//! Exact rational numbers, the coefficients of the symbolic core.
//!
//! Invariant (stated here, kept by every constructor): `den > 0` and
//! `gcd(|num|, den) == 1`, so equal values have equal representations.
//!
//! Every path from spec input uses the `checked_*` methods, which return
//! `None` on overflow (the caller turns it into a spanned error). The
//! operators `+ − * /` panic on overflow and serve the symbolic core only:
//! its coefficients do not depend on the spec's values (the parameters stay
//! symbols), they are the small integers and halves of T = ½ m v² and its
//! derivatives, so no spec can make them overflow.

use core::cmp::Ordering;
use core::fmt;

/// An exact rational number `num / den` in lowest terms with `den > 0`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Rational {
    num: i128,
    den: i128,
}

fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

/// The full 256-bit product `a · b` as (high, low) halves.
fn mul_wide(a: u128, b: u128) -> (u128, u128) {
    let (a1, a0) = (a >> 64, a & u64::MAX as u128);
    let (b1, b0) = (b >> 64, b & u64::MAX as u128);
    let (p00, p01, p10, p11) = (a0 * b0, a0 * b1, a1 * b0, a1 * b1);
    // p01 + p10 + (p00 >> 64) may carry past 128 bits.
    let (mid, c1) = p01.overflowing_add(p10);
    let (mid, c2) = mid.overflowing_add(p00 >> 64);
    let lo = (mid << 64) | (p00 & u64::MAX as u128);
    let hi = p11 + (mid >> 64) + (((c1 as u128) + (c2 as u128)) << 64);
    (hi, lo)
}

/// The value `2^e` as an `f64`, for `-1022 ≤ e ≤ 1023`.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// `n / d` (`0 < n, d < 2^127`) rounded to `p` significant bits, ties to
/// even, with the smallest normal exponent `emin` (below it the precision
/// shrinks as in IEEE 754 subnormals). Exact binary long division: the
/// remainder stays below `d < 2^127`, so doubling it never overflows.
fn round_binary(n: u128, d: u128, p: u32, emin: i32) -> f64 {
    let q0 = n / d;
    let mut r = n % d;
    // Exponent of the leading bit: value in [2^e, 2^(e+1)).
    let e = if q0 > 0 {
        127 - q0.leading_zeros() as i32
    } else {
        // r/d < 1: the first 1 bit of the fraction; r ≥ d/2^k for some k ≤ 127.
        let mut k = 0;
        let mut t = r;
        loop {
            k += 1;
            t <<= 1;
            if t >= d {
                break;
            }
        }
        -k
    };
    // Weight of the last kept bit.
    let u = e.max(emin) - (p as i32 - 1);
    let (mut m, round, sticky);
    if u >= 0 {
        let u = u as u32;
        m = q0 >> u;
        let low = if u == 0 { 0 } else { q0 & ((1u128 << u) - 1) };
        if u == 0 {
            r <<= 1;
            round = r >= d;
            if round {
                r -= d;
            }
            sticky = r != 0;
        } else {
            round = (low >> (u - 1)) & 1 == 1;
            sticky = low & ((1u128 << (u - 1)) - 1) != 0 || r != 0;
        }
    } else {
        // m = floor(n·2^(-u)/d): the integer part, then -u fraction bits.
        m = q0;
        for _ in 0..(-u) {
            r <<= 1;
            m <<= 1;
            if r >= d {
                r -= d;
                m |= 1;
            }
        }
        r <<= 1;
        round = r >= d;
        if round {
            r -= d;
        }
        sticky = r != 0;
    }
    if round && (sticky || m & 1 == 1) {
        m += 1;
    }
    // m ≤ 2^p, exact in f64; the power of two scales exactly.
    m as f64 * pow2(u)
}

impl Rational {
    pub const ZERO: Rational = Rational { num: 0, den: 1 };
    pub const ONE: Rational = Rational { num: 1, den: 1 };

    /// `num / den`, reduced. Returns `None` when `den == 0` or when the
    /// reduced numerator or denominator is `i128::MIN` (whose magnitude has
    /// no `i128`), so every value's negation and magnitude exist.
    pub fn new(num: i128, den: i128) -> Option<Rational> {
        if den == 0 {
            return None;
        }
        let (na, da) = (num.unsigned_abs(), den.unsigned_abs());
        let g = gcd(na, da);
        let (n, d) = (na / g, da / g);
        let n = i128::try_from(n).ok()?;
        let d = i128::try_from(d).ok()?;
        Some(Rational {
            num: if (num < 0) != (den < 0) { -n } else { n },
            den: d,
        })
    }
    pub const fn int(n: i64) -> Rational {
        Rational {
            num: n as i128,
            den: 1,
        }
    }

    pub fn numer(self) -> i128 {
        self.num
    }
    pub fn denom(self) -> i128 {
        self.den
    }
    pub fn is_zero(self) -> bool {
        self.num == 0
    }
    pub fn is_one(self) -> bool {
        self.num == 1 && self.den == 1
    }
    pub fn is_integer(self) -> bool {
        self.den == 1
    }
    pub fn is_negative(self) -> bool {
        self.num < 0
    }
    pub fn abs(self) -> Rational {
        Rational {
            num: self.num.abs(),
            den: self.den,
        }
    }

    pub fn checked_add(self, o: Rational) -> Option<Rational> {
        // Both denominators are positive and below 2^127, so their gcd fits.
        let g = gcd(self.den as u128, o.den as u128) as i128;
        let l = (self.den / g).checked_mul(o.den)?;
        let a = self.num.checked_mul(l / self.den)?;
        let b = o.num.checked_mul(l / o.den)?;
        Rational::new(a.checked_add(b)?, l)
    }
    pub fn checked_sub(self, o: Rational) -> Option<Rational> {
        self.checked_add(-o)
    }
    pub fn checked_mul(self, o: Rational) -> Option<Rational> {
        let g1 = gcd(self.num.unsigned_abs(), o.den as u128).max(1) as i128;
        let g2 = gcd(o.num.unsigned_abs(), self.den as u128).max(1) as i128;
        let n = (self.num / g1).checked_mul(o.num / g2)?;
        let d = (self.den / g2).checked_mul(o.den / g1)?;
        Rational::new(n, d)
    }
    pub fn checked_div(self, o: Rational) -> Option<Rational> {
        if o.num == 0 {
            return None;
        }
        self.checked_mul(Rational::new(o.den, o.num)?)
    }
    /// `self^e` by squaring. The size of the result is bounded before any
    /// multiplication: unless the base is 0 or ±1, a numerator or
    /// denominator of magnitude ≥ 2 gives at least `2^e`, so `e ≥ 127`
    /// overflows `i128` and is refused at once (no loop over `e`).
    pub fn checked_pow(self, e: u32) -> Option<Rational> {
        if e == 0 {
            return Some(Rational::ONE);
        }
        if self.num == 0 || (self.den == 1 && self.num.unsigned_abs() == 1) {
            let odd = e % 2 == 1;
            return Some(if self.num < 0 && !odd { -self } else { self });
        }
        // Lower bound of the result's size: ⌊log2 |x|⌋ · e bits.
        let bits = self
            .num
            .unsigned_abs()
            .ilog2()
            .max(self.den.unsigned_abs().ilog2());
        if e >= 127 || bits.saturating_mul(e) >= 127 {
            return None;
        }
        let (mut base, mut e, mut r) = (self, e, Rational::ONE);
        loop {
            if e & 1 == 1 {
                r = r.checked_mul(base)?;
            }
            e >>= 1;
            if e == 0 {
                return Some(r);
            }
            base = base.checked_mul(base)?;
        }
    }

    /// Parses a decimal literal such as `79.5`, `-0.4346`, `1.2e-3` exactly.
    /// Leading zeros of the integer part and trailing zeros of the fraction
    /// do not count against the 38 significant digits `i128` holds.
    pub fn parse_decimal(s: &str) -> Option<Rational> {
        let s = s.trim();
        let (mant, exp) = match s.find(['e', 'E']) {
            Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
            None => (s, 0),
        };
        let (neg, mant) = match mant.strip_prefix('-') {
            Some(m) => (true, m),
            None => (false, mant.strip_prefix('+').unwrap_or(mant)),
        };
        let (int, frac) = match mant.split_once('.') {
            Some((a, b)) => (a, b),
            None => (mant, ""),
        };
        if int.is_empty() && frac.is_empty() {
            return None;
        }
        if !int.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit()) {
            return None;
        }
        let int = int.trim_start_matches('0');
        let frac = frac.trim_end_matches('0');
        let mut num: i128 = 0;
        for b in int.bytes().chain(frac.bytes()) {
            num = num.checked_mul(10)?.checked_add((b - b'0') as i128)?;
        }
        if num == 0 {
            return Some(Rational::ZERO);
        }
        let scale = i64::from(exp) - i64::try_from(frac.len()).ok()?;
        // 10^38 is the largest power of ten in i128.
        if scale.unsigned_abs() > 38 {
            return None;
        }
        let p = 10i128.checked_pow(scale.unsigned_abs() as u32)?;
        let r = if scale >= 0 {
            Rational::new(num.checked_mul(p)?, 1)?
        } else {
            Rational::new(num, p)?
        };
        Some(if neg { -r } else { r })
    }

    /// The nearest `f64` (ties to even), exactly: binary long division of
    /// the numerator by the denominator. Every `i128` rational lies within
    /// [2^-127, 2^127) in magnitude, so the result is finite and normal.
    pub fn to_f64(self) -> f64 {
        self.to_float(53, -1022)
    }
    /// The nearest `f32` (ties to even), rounded once from the exact value.
    /// Finite for every `i128` rational (|x| < 2^127 < `f32::MAX`); values
    /// below `f32::MIN_POSITIVE` in magnitude round to an `f32` subnormal.
    pub fn to_f32(self) -> f32 {
        // The value is a multiple of 2^-149 with at most 24 significant
        // bits, so the conversion from f64 is exact.
        self.to_float(24, -126) as f32
    }
    fn to_float(self, p: u32, emin: i32) -> f64 {
        if self.num == 0 {
            return 0.0;
        }
        let x = round_binary(self.num.unsigned_abs(), self.den as u128, p, emin);
        if self.num < 0 {
            -x
        } else {
            x
        }
    }
}

impl core::ops::Neg for Rational {
    type Output = Rational;
    fn neg(self) -> Rational {
        Rational {
            num: -self.num,
            den: self.den,
        }
    }
}

macro_rules! op {
    ($tr:ident, $f:ident, $checked:ident, $what:literal) => {
        impl core::ops::$tr for Rational {
            type Output = Rational;
            fn $f(self, o: Rational) -> Rational {
                self.$checked(o)
                    .unwrap_or_else(|| panic!(concat!("rational overflow in ", $what)))
            }
        }
    };
}
op!(Add, add, checked_add, "addition");
op!(Mul, mul, checked_mul, "multiplication");
op!(Div, div, checked_div, "division");
impl core::ops::Sub for Rational {
    type Output = Rational;
    fn sub(self, o: Rational) -> Rational {
        self + (-o)
    }
}

impl PartialOrd for Rational {
    fn partial_cmp(&self, o: &Rational) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Rational {
    fn cmp(&self, o: &Rational) -> Ordering {
        // a/b ? c/d  <=>  a·d ? c·b (b, d > 0), compared exactly in 256 bits.
        let (sa, sb) = (self.num.signum(), o.num.signum());
        if sa != sb {
            return sa.cmp(&sb);
        }
        let l = mul_wide(self.num.unsigned_abs(), o.den as u128);
        let r = mul_wide(o.num.unsigned_abs(), self.den as u128);
        if sa >= 0 {
            l.cmp(&r)
        } else {
            r.cmp(&l)
        }
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_parsing_is_exact() {
        assert_eq!(
            Rational::parse_decimal("0.4346"),
            Rational::new(4346, 10000)
        );
        assert_eq!(Rational::parse_decimal("-1.5e2"), Some(Rational::int(-150)));
        assert_eq!(Rational::parse_decimal("79.5"), Rational::new(159, 2));
        assert_eq!(Rational::parse_decimal("1e-3"), Rational::new(1, 1000));
        assert_eq!(Rational::parse_decimal("abc"), None);
        assert_eq!(
            Rational::parse_decimal("0001.2500000000000000000000000000000000000000000"),
            Rational::new(5, 4)
        );
        assert_eq!(
            Rational::parse_decimal("1e-38"),
            Rational::new(1, 10i128.pow(38))
        );
        assert_eq!(Rational::parse_decimal("1e-39"), None);
        assert_eq!(Rational::parse_decimal("1.5e-2147483648"), None);
        assert_eq!(
            Rational::parse_decimal("0e-2147483648"),
            Some(Rational::ZERO)
        );
        assert_eq!(
            Rational::parse_decimal("1234567890123456789012345678901234567890"),
            None
        );
        assert_eq!(Rational::parse_decimal("."), None);
    }

    #[test]
    fn conversion_rounds_correctly() {
        // 0.1 is not representable; parse gives the correctly rounded value.
        assert_eq!(Rational::new(1, 10).unwrap().to_f64(), 0.1);
        assert_eq!(Rational::new(1, 3).unwrap().to_f64(), 1.0 / 3.0);
        assert_eq!(Rational::new(-2, 3).unwrap().to_f32(), -2.0f32 / 3.0);
        let x = Rational::parse_decimal("34.5507").unwrap();
        assert_eq!(x.to_f64(), 34.5507);
    }

    /// (numerator, denominator, f64 bits, f32 bits): the correctly rounded
    /// values computed independently in Python 3 with exact integers
    /// (`fractions.Fraction`, rounding to p bits ties-to-even; the f64 column
    /// also equals CPython's `float(Fraction(n, d))`), hard-coded here.
    const ORACLE: &[(i128, i128, u64, u32)] = &[
        (1, i128::MAX, 0x3800000000000000, 0x00400000),
        (i128::MAX, 1, 0x47e0000000000000, 0x7f000000),
        (i128::MAX, i128::MAX - 1, 0x3ff0000000000000, 0x3f800000),
        // Denominator above 3.4e37: the old decimal expansion overflowed here.
        (
            12345678901234567890,
            35000000000000000000000000000000000000,
            0x3c1a06f36d41d243,
            0x20d0379b,
        ),
        (
            -1,
            30000000000000000000000000000000000007,
            0xb826af7c58b8ba14,
            0x81357be3,
        ),
        // Ties to even.
        (9007199254740993, 1, 0x4340000000000000, 0x5a000000),
        (16777217, 1, 0x4170000010000000, 0x4b800000),
        (16777219, 1, 0x4170000030000000, 0x4b800002),
        // f32 subnormals.
        (3, i128::MAX, 0x3818000000000000, 0x00c00000),
        (
            i128::MAX - 2,
            (1 << 126) + 1,
            0x4000000000000000,
            0x40000000,
        ),
        (7, i128::MAX - 2, 0x382c000000000000, 0x01600000),
        (i128::MAX, 3, 0x47c5555555555555, 0x7e2aaaab),
        (
            1,
            100000000000000000000000000000000000000,
            0x380b38fb9daa78e4,
            0x006ce3ee,
        ),
        (
            99999999999999999999999999999999999999,
            100000000000000000000000000000000000000,
            0x3ff0000000000000,
            0x3f800000,
        ),
        (1 << 126, i128::MAX, 0x3fe0000000000000, 0x3f000000),
    ];

    #[test]
    fn conversion_matches_an_independent_exact_rounding() {
        for &(n, d, b64, b32) in ORACLE {
            let r = Rational::new(n, d).unwrap();
            assert_eq!(r.to_f64().to_bits(), b64, "{n}/{d} to f64");
            assert_eq!(r.to_f32().to_bits(), b32, "{n}/{d} to f32");
        }
    }

    #[test]
    fn conversion_agrees_with_ieee_division_of_exact_operands() {
        // n, d < 2^53 are exact in f64, and IEEE division rounds n/d
        // correctly: an oracle independent of the long division.
        let mut x: u64 = 0x9E3779B97F4A7C15;
        for _ in 0..20000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let n = (x >> 11) as i128 >> (x % 40);
            let d = ((x.rotate_left(29) >> 11) as i128 >> (x % 23)).max(1);
            let r = Rational::new(n, d).unwrap();
            assert_eq!(r.to_f64(), n as f64 / d as f64, "{n}/{d}");
        }
    }

    #[test]
    fn extreme_values_neither_panic_nor_wrap() {
        assert_eq!(Rational::new(i128::MIN, 1), None);
        assert_eq!(Rational::new(1, i128::MIN), None);
        assert_eq!(Rational::new(i128::MIN, 2), Rational::new(-(1 << 126), 1));
        let big = Rational::new(i128::MAX, 1).unwrap();
        assert_eq!(big.checked_add(Rational::ONE), None);
        assert_eq!(big.checked_mul(Rational::int(2)), None);
        assert_eq!((-big).checked_sub(Rational::int(2)), None);
        let tiny = Rational::new(1, i128::MAX).unwrap();
        assert_eq!(tiny.checked_mul(tiny), None);
        assert!(tiny < Rational::new(1, i128::MAX - 1).unwrap());
        // Exact order where the cross products need 256 bits.
        let a = Rational::new(i128::MAX, i128::MAX - 1).unwrap();
        let b = Rational::new(i128::MAX - 1, i128::MAX - 2).unwrap();
        assert!(a < b && -b < -a);
    }

    #[test]
    fn powers_are_bounded_before_computing() {
        let t0 = std::time::Instant::now();
        assert_eq!(
            Rational::ONE.checked_pow(1_000_000_000),
            Some(Rational::ONE)
        );
        assert_eq!(
            Rational::int(-1).checked_pow(1_000_000_001),
            Some(Rational::int(-1))
        );
        assert_eq!(
            Rational::int(-1).checked_pow(4_000_000_000),
            Some(Rational::ONE)
        );
        assert_eq!(Rational::ZERO.checked_pow(u32::MAX), Some(Rational::ZERO));
        assert_eq!(Rational::int(2).checked_pow(u32::MAX), None);
        assert_eq!(Rational::new(1, 2).unwrap().checked_pow(127), None);
        assert!(t0.elapsed().as_millis() < 100);
        assert_eq!(
            Rational::int(2).checked_pow(126),
            Rational::new(1 << 126, 1)
        );
        // 3^80 = 147808829414345923316083210206383297601 (Python) fits; 3^81 does not.
        assert_eq!(
            Rational::int(3).checked_pow(80),
            Rational::new(147808829414345923316083210206383297601, 1)
        );
        assert_eq!(Rational::int(3).checked_pow(81), None);
    }

    #[test]
    fn arithmetic_and_order() {
        let a = Rational::new(1, 2).unwrap();
        let b = Rational::new(1, 3).unwrap();
        assert_eq!(a + b, Rational::new(5, 6).unwrap());
        assert_eq!(a - b, Rational::new(1, 6).unwrap());
        assert_eq!(a * b, Rational::new(1, 6).unwrap());
        assert_eq!(a / b, Rational::new(3, 2).unwrap());
        assert!(b < a && -a < b);
        assert_eq!(Rational::new(2, -4).unwrap(), Rational::new(-1, 2).unwrap());
    }
}
