//! Physical dimensions and the quantities of a spec ("79.5*0.4346 kg").
//!
//! A [`Dim`] is a product kg^M · m^L · s^T with small integer exponents;
//! angles are dimensionless. A [`Quantity`] is an exact value in SI base
//! units and its dimension; degrees are accepted only where an angle is
//! expected and are converted with `f64` (π is not rational).

use crate::rational::Rational;
use core::fmt;

/// The dimension kg^`m` · m^`l` · s^`t`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default, PartialOrd, Ord)]
pub struct Dim {
    pub m: i8,
    pub l: i8,
    pub t: i8,
}

impl Dim {
    pub const NONE: Dim = Dim { m: 0, l: 0, t: 0 };
    pub const MASS: Dim = Dim { m: 1, l: 0, t: 0 };
    pub const LENGTH: Dim = Dim { m: 0, l: 1, t: 0 };
    pub const TIME: Dim = Dim { m: 0, l: 0, t: 1 };
    pub const ACCEL: Dim = Dim { m: 0, l: 1, t: -2 };
    pub const FORCE: Dim = Dim { m: 1, l: 1, t: -2 };
    pub const ENERGY: Dim = Dim { m: 1, l: 2, t: -2 };
    pub const INERTIA: Dim = Dim { m: 1, l: 2, t: 0 };
    pub const MASS_LENGTH: Dim = Dim { m: 1, l: 1, t: 0 };

    /// `self^e`; `None` when an exponent leaves `i8`.
    pub fn checked_pow(self, e: i8) -> Option<Dim> {
        Some(Dim {
            m: self.m.checked_mul(e)?,
            l: self.l.checked_mul(e)?,
            t: self.t.checked_mul(e)?,
        })
    }
    /// `self · o`; `None` when an exponent leaves `i8`.
    pub fn checked_mul(self, o: Dim) -> Option<Dim> {
        Some(Dim {
            m: self.m.checked_add(o.m)?,
            l: self.l.checked_add(o.l)?,
            t: self.t.checked_add(o.t)?,
        })
    }
    /// `self / o`; `None` when an exponent leaves `i8`.
    pub fn checked_div(self, o: Dim) -> Option<Dim> {
        Some(Dim {
            m: self.m.checked_sub(o.m)?,
            l: self.l.checked_sub(o.l)?,
            t: self.t.checked_sub(o.t)?,
        })
    }
    /// `self^e` for the derivation's own dimensions (see the operators).
    pub fn pow(self, e: i8) -> Dim {
        self.checked_pow(e).expect(INTERNAL)
    }
    /// The SI name used in prints: "N", "N·m", "kg·m", "m/s^2", ….
    pub fn unit_name(self) -> String {
        match self {
            Dim::NONE => return "1".into(),
            Dim::FORCE => return "N".into(),
            Dim::ENERGY => return "N·m".into(),
            _ => {}
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (e, s) in [(self.m, "kg"), (self.l, "m"), (self.t, "s")] {
            // i16: the magnitude of −128 has no i8.
            let part = |e: i16| {
                if e == 1 {
                    s.to_string()
                } else {
                    format!("{s}^{e}")
                }
            };
            if e > 0 {
                num.push(part(e.into()));
            } else if e < 0 {
                den.push(part(-i16::from(e)));
            }
        }
        let n = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("·")
        };
        if den.is_empty() {
            n
        } else {
            format!("{n}/{}", den.join("·"))
        }
    }
}

/// The operators serve the derivation, whose dimensions come from a fixed
/// table (a spec value must have its field's dimension, checked with the
/// `checked_*` forms at parse time), with exponents of at most a few units:
/// they cannot leave `i8`, and would panic rather than wrap if they did.
const INTERNAL: &str = "dimension exponent beyond i8 in the derivation (internal error)";

impl core::ops::Mul for Dim {
    type Output = Dim;
    fn mul(self, o: Dim) -> Dim {
        self.checked_mul(o).expect(INTERNAL)
    }
}

impl core::ops::Div for Dim {
    type Output = Dim;
    fn div(self, o: Dim) -> Dim {
        self.checked_div(o).expect(INTERNAL)
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.unit_name())
    }
}

/// A parsed quantity: exact SI value, its dimension, and whether it was
/// written in degrees (then `value` is in degrees and [`Quantity::radians`]
/// converts it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    pub value: Rational,
    pub dim: Dim,
    pub degrees: bool,
}

impl Quantity {
    /// The value of an angle in radians (degrees converted).
    pub fn radians(&self) -> f64 {
        if self.degrees {
            self.value.to_f64().to_radians()
        } else {
            self.value.to_f64()
        }
    }
}

/// Parses `"<number>[*<number>…] <unit>"`, e.g. `"79.5*0.4346 kg"`,
/// `"9.81 m/s^2"`, `"1.2 kg*m^2"`, `"60 deg"`. The unit is required; a bare
/// dimensionless number must say so with `"1"` or `"rad"`.
pub fn parse_quantity(text: &str) -> Result<Quantity, String> {
    let text = text.trim();
    let split = text
        .find(|c: char| c.is_whitespace())
        .ok_or_else(|| format!("missing unit in \"{}\"", short(text)))?;
    let (num, unit) = (text[..split].trim(), text[split..].trim());
    let value = NumParser {
        s: num.as_bytes(),
        i: 0,
        text: num,
        depth: 0,
    }
    .parse()?;
    let (dim, degrees) = parse_unit(unit)?;
    Ok(Quantity {
        value,
        dim,
        degrees,
    })
}

/// `expr = term (('+'|'-') term)*`, `term = power (('*'|'/') power)*`,
/// `power = atom ('^' integer)?`, `atom = decimal | '(' expr ')'`; exact.
struct NumParser<'a> {
    s: &'a [u8],
    i: usize,
    text: &'a str,
    /// Parentheses open at `i`.
    depth: usize,
}

/// The deepest nesting of parentheses in a value (the parser recurses).
pub const MAX_NESTING: usize = 64;
/// The largest exponent of `^` in a value: any base but 0 and ±1 overflows
/// `i128` beyond it.
pub const MAX_EXPONENT: u32 = 127;

impl NumParser<'_> {
    fn parse(mut self) -> Result<Rational, String> {
        let v = self.expr()?;
        if self.i != self.s.len() {
            return Err(format!(
                "\"{}\" is not a number (unexpected '{}')",
                short(self.text),
                self.text[self.i..].chars().next().unwrap_or('?')
            ));
        }
        Ok(v)
    }
    fn overflow(&self) -> String {
        format!("\"{}\" is too long to hold exactly", short(self.text))
    }
    fn expr(&mut self) -> Result<Rational, String> {
        let mut v = self.term()?;
        while let Some(&c) = self.s.get(self.i) {
            if c != b'+' && c != b'-' {
                break;
            }
            self.i += 1;
            let t = self.term()?;
            let t = if c == b'-' { -t } else { t };
            v = v.checked_add(t).ok_or_else(|| self.overflow())?;
        }
        Ok(v)
    }
    fn term(&mut self) -> Result<Rational, String> {
        let mut v = self.power()?;
        while let Some(&c) = self.s.get(self.i) {
            if c != b'*' && c != b'/' {
                break;
            }
            self.i += 1;
            let t = self.power()?;
            v = if c == b'*' {
                v.checked_mul(t).ok_or_else(|| self.overflow())?
            } else {
                if t.is_zero() {
                    return Err(format!("\"{}\" divides by zero", short(self.text)));
                }
                v.checked_div(t).ok_or_else(|| self.overflow())?
            };
        }
        Ok(v)
    }
    fn power(&mut self) -> Result<Rational, String> {
        let base = self.atom()?;
        if self.s.get(self.i) == Some(&b'^') {
            self.i += 1;
            let start = self.i;
            while self.s.get(self.i).is_some_and(|c| c.is_ascii_digit()) {
                self.i += 1;
            }
            let digits = &self.text[start..self.i];
            if digits.is_empty() {
                return Err(format!("\"{}\": bad exponent", short(self.text)));
            }
            let e: u32 = match digits.trim_start_matches('0').len() {
                0 => 0,
                1..=3 => digits.parse().unwrap_or(u32::MAX),
                _ => u32::MAX,
            };
            if e > MAX_EXPONENT {
                return Err(format!(
                    "\"{}\": the exponent {} exceeds {MAX_EXPONENT}",
                    short(self.text),
                    if digits.len() > 12 { "^…" } else { digits }
                ));
            }
            return base.checked_pow(e).ok_or_else(|| self.overflow());
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<Rational, String> {
        if self.s.get(self.i) == Some(&b'(') {
            if self.depth == MAX_NESTING {
                return Err(format!(
                    "\"{}\": parentheses nested deeper than {MAX_NESTING} levels",
                    short(self.text)
                ));
            }
            self.i += 1;
            self.depth += 1;
            let v = self.expr()?;
            self.depth -= 1;
            if self.s.get(self.i) != Some(&b')') {
                return Err(format!("\"{}\": missing ')'", short(self.text)));
            }
            self.i += 1;
            return Ok(v);
        }
        let start = self.i;
        if self.s.get(self.i) == Some(&b'-') {
            self.i += 1;
        }
        while let Some(&c) = self.s.get(self.i) {
            let exp_sign = (c == b'-' || c == b'+')
                && self.i > start
                && matches!(self.s[self.i - 1], b'e' | b'E');
            if c.is_ascii_digit() || c == b'.' || c == b'e' || c == b'E' || exp_sign {
                self.i += 1;
            } else {
                break;
            }
        }
        let t = &self.text[start..self.i];
        Rational::parse_decimal(t).ok_or_else(|| {
            format!(
                "\"{}\" is not a decimal number (or has more than 38 significant digits or a power of ten beyond 10^±38)",
                short(if t.is_empty() { self.text } else { t })
            )
        })
    }
}

/// A long text shortened for a message.
fn short(s: &str) -> String {
    match s.char_indices().nth(40) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

fn parse_unit(unit: &str) -> Result<(Dim, bool), String> {
    let mut dim = Dim::NONE;
    let mut degrees = false;
    let mut sign: i8 = 1;
    let normalized = unit.replace(['·', ' '], "*");
    let mut rest = normalized.as_str();
    while !rest.is_empty() {
        let end = rest.find(['*', '/']).unwrap_or(rest.len());
        let token = &rest[..end];
        if !token.is_empty() {
            let overflow = || {
                format!(
                    "the exponents of unit \"{}\" exceed the range −128…127",
                    short(unit)
                )
            };
            let (base, exp) = match token.split_once('^') {
                Some((b, e)) => (
                    b,
                    e.parse::<i8>().map_err(|_| {
                        format!("bad exponent \"{}\" in unit \"{}\"", short(e), short(unit))
                    })?,
                ),
                None => (token, 1),
            };
            let d = match base {
                "kg" => Dim::MASS,
                "m" => Dim::LENGTH,
                "s" => Dim::TIME,
                "N" => Dim::FORCE,
                "J" => Dim::ENERGY,
                "rad" | "1" => Dim::NONE,
                "deg" => {
                    degrees = true;
                    Dim::NONE
                }
                _ => {
                    return Err(format!(
                        "unknown unit \"{}\" in \"{}\" (known: kg, m, s, N, J, rad, deg, 1)",
                        short(base),
                        short(unit)
                    ))
                }
            };
            dim = exp
                .checked_mul(sign)
                .and_then(|e| d.checked_pow(e))
                .and_then(|d| dim.checked_mul(d))
                .ok_or_else(overflow)?;
        }
        if end == rest.len() {
            break;
        }
        if rest.as_bytes()[end] == b'/' {
            sign = -1;
        }
        rest = &rest[end + 1..];
    }
    Ok((dim, degrees))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units() {
        let q = parse_quantity("9.81 m/s^2").unwrap();
        assert_eq!(q.dim, Dim::ACCEL);
        assert_eq!(q.value, Rational::parse_decimal("9.81").unwrap());
        assert_eq!(parse_quantity("1.2 kg*m^2").unwrap().dim, Dim::INERTIA);
        assert_eq!(parse_quantity("1.2 kg m^2").unwrap().dim, Dim::INERTIA);
        assert_eq!(parse_quantity("2 N·m").unwrap().dim, Dim::ENERGY);
        let q = parse_quantity("79.5*0.4346 kg").unwrap();
        assert_eq!(q.value, Rational::parse_decimal("34.5507").unwrap());
        assert!(parse_quantity("60 deg").unwrap().degrees);
        assert!(parse_quantity("3.0").unwrap_err().contains("missing unit"));
        let q = parse_quantity("0.6033+0.2429*(1-0.5002) m").unwrap();
        assert_eq!(q.value, Rational::parse_decimal("0.72470142").unwrap());
        let q = parse_quantity("79.5*1.741^2/12 kg*m^2").unwrap();
        assert_eq!(
            q.value,
            Rational::parse_decimal("240.9709395").unwrap() / Rational::int(12)
        );
        assert!(parse_quantity("1/0 m")
            .unwrap_err()
            .contains("divides by zero"));
        assert!(parse_quantity("3 furlong")
            .unwrap_err()
            .contains("unknown unit"));
    }

    #[test]
    fn unit_exponents_never_wrap() {
        // i8 exponents: 127 + 127 + 3 wrapped to 1 (a length) before.
        let e = parse_quantity("1 m^127*m^127*m^3").unwrap_err();
        assert!(e.contains("exceed the range"), "{e}");
        assert!(parse_quantity("1 m^127/m^-128").is_err());
        assert!(parse_quantity("1 kg/kg^-128").is_err());
        assert!(parse_quantity("1 s^999")
            .unwrap_err()
            .contains("bad exponent"));
        assert_eq!(parse_quantity("1 m^127/m^126").unwrap().dim, Dim::LENGTH);
    }

    #[test]
    fn nesting_and_exponents_are_limited() {
        let ok = format!("{}2{} m", "(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
        assert_eq!(parse_quantity(&ok).unwrap().value, Rational::int(2));
        let deep = format!("{}2{} m", "(".repeat(100_000), ")".repeat(100_000));
        let e = parse_quantity(&deep).unwrap_err();
        assert!(e.contains("nested deeper than 64"), "{e}");
        assert!(e.len() < 200, "{e}");
        let t0 = std::time::Instant::now();
        let e = parse_quantity("1^1000000000 m").unwrap_err();
        assert!(e.contains("exponent 1000000000 exceeds 127"), "{e}");
        assert!(parse_quantity("1^99999999999999999999999 m")
            .unwrap_err()
            .contains("exceeds 127"));
        assert!(t0.elapsed().as_millis() < 100);
        assert_eq!(parse_quantity("1^127 m").unwrap().value, Rational::ONE);
        assert_eq!(parse_quantity("2^0 m").unwrap().value, Rational::ONE);
        assert!(parse_quantity("2^127 m").unwrap_err().contains("too long"));
        assert!(parse_quantity("2^ m").unwrap_err().contains("bad exponent"));
    }

    #[test]
    fn names_units() {
        assert_eq!(Dim::FORCE.unit_name(), "N");
        assert_eq!(Dim::MASS_LENGTH.unit_name(), "kg·m");
        assert_eq!(Dim::ACCEL.unit_name(), "m/s^2");
        assert_eq!(Dim::INERTIA.unit_name(), "kg·m^2");
        // −128 printed without negating an i8 (a debug-build panic before).
        let d = parse_quantity("1 m^-128").unwrap().dim;
        assert_eq!(d.unit_name(), "1/m^128");
    }
}
