//! Exact rational numbers, the coefficients of the symbolic core.
//!
//! Invariant (stated here, kept by every constructor): `den > 0` and
//! `gcd(|num|, den) == 1`, so equal values have equal representations.
//! Arithmetic is checked; an overflow of `i128` is an internal error (the
//! coefficients of the Lagrange equations stay small integers and halves,
//! and parameter values are short decimals), reported by a panic that
//! names the operation.

use core::cmp::Ordering;
use core::fmt;

/// An exact rational number `num / den` in lowest terms with `den > 0`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Rational {
    num: i128,
    den: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

impl Rational {
    pub const ZERO: Rational = Rational { num: 0, den: 1 };
    pub const ONE: Rational = Rational { num: 1, den: 1 };

    /// `num / den`, reduced. Returns `None` when `den == 0` or on overflow.
    pub fn new(num: i128, den: i128) -> Option<Rational> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den);
        let (mut n, mut d) = (num / g, den / g);
        if d < 0 {
            n = n.checked_neg()?;
            d = d.checked_neg()?;
        }
        Some(Rational { num: n, den: d })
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
        let g = gcd(self.den, o.den);
        let l = (self.den / g).checked_mul(o.den)?;
        let a = self.num.checked_mul(l / self.den)?;
        let b = o.num.checked_mul(l / o.den)?;
        Rational::new(a.checked_add(b)?, l)
    }
    pub fn checked_mul(self, o: Rational) -> Option<Rational> {
        let g1 = gcd(self.num, o.den).max(1);
        let g2 = gcd(o.num, self.den).max(1);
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
    /// `self^e` for a small integer exponent.
    pub fn checked_pow(self, e: u32) -> Option<Rational> {
        let mut r = Rational::ONE;
        for _ in 0..e {
            r = r.checked_mul(self)?;
        }
        Some(r)
    }

    /// Parses a decimal literal such as `79.5`, `-0.4346`, `1.2e-3` exactly.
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
        let mut num: i128 = 0;
        for b in int.bytes().chain(frac.bytes()) {
            num = num.checked_mul(10)?.checked_add((b - b'0') as i128)?;
        }
        let scale = exp - frac.len() as i32;
        if scale.unsigned_abs() > 30 {
            return None;
        }
        let p = 10i128.pow(scale.unsigned_abs());
        let r = if scale >= 0 {
            Rational::new(num.checked_mul(p)?, 1)?
        } else {
            Rational::new(num, p)?
        };
        Some(if neg { -r } else { r })
    }

    /// The nearest `f64`, correctly rounded (through a 40-digit decimal
    /// expansion that `str::parse` rounds once).
    pub fn to_f64(self) -> f64 {
        self.to_decimal_string(40).parse().unwrap_or(f64::NAN)
    }
    /// The nearest `f32`, correctly rounded from the exact value.
    pub fn to_f32(self) -> f32 {
        self.to_decimal_string(40).parse().unwrap_or(f32::NAN)
    }

    /// Scientific notation with `digits` significant digits, truncated
    /// (enough digits make the final rounding by `parse` exact in practice).
    fn to_decimal_string(self, digits: usize) -> String {
        if self.num == 0 {
            return "0".into();
        }
        let neg = self.num < 0;
        let n = self.num.unsigned_abs();
        let d = self.den as u128;
        // Integer part and remainder, then digits by long division.
        let mut out = String::new();
        let int = n / d;
        let mut rem = n % d;
        let mut exp10: i32;
        let mut ds: Vec<u8> = Vec::new();
        if int > 0 {
            let s = int.to_string();
            exp10 = s.len() as i32 - 1;
            ds.extend(s.bytes().map(|b| b - b'0'));
        } else {
            exp10 = -1;
            // Skip leading zeros of the fraction.
            loop {
                rem *= 10;
                if rem / d > 0 {
                    break;
                }
                exp10 -= 1;
            }
            ds.push((rem / d) as u8);
            rem %= d;
        }
        while ds.len() < digits {
            rem *= 10;
            ds.push((rem / d) as u8);
            rem %= d;
        }
        if rem != 0 {
            // Sticky digit so that a value just above a rounding midpoint
            // is not mistaken for the midpoint.
            ds.push(1);
        }
        if neg {
            out.push('-');
        }
        out.push((b'0' + ds[0]) as char);
        out.push('.');
        for &x in &ds[1..] {
            out.push((b'0' + x) as char);
        }
        out.push_str(&format!("e{exp10}"));
        out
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
        // a/b ? c/d  <=>  a*d ? c*b (b, d > 0); widen through f64 only on overflow.
        match (self.num.checked_mul(o.den), o.num.checked_mul(self.den)) {
            (Some(a), Some(b)) => a.cmp(&b),
            _ => self.to_f64().total_cmp(&o.to_f64()),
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
