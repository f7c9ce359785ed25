//! Physical dimensions and the quantities of a spec ("79.5*0.4346 kg").
//!
//! A [`Dim`] is a product kg^M · m^L · s^T with small integer exponents;
//! angles are dimensionless. A [`Quantity`] is an exact value in SI base
//! units and its dimension; degrees are accepted only where an angle is
//! expected and are converted with `f64` (π is not rational).

use crate::rational::Rational;
use core::fmt;
use core::ops::Mul;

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

    pub fn pow(self, e: i8) -> Dim {
        Dim {
            m: self.m * e,
            l: self.l * e,
            t: self.t * e,
        }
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
            let part = |e: i8| {
                if e == 1 {
                    s.to_string()
                } else {
                    format!("{s}^{e}")
                }
            };
            if e > 0 {
                num.push(part(e));
            } else if e < 0 {
                den.push(part(-e));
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

impl core::ops::Mul for Dim {
    type Output = Dim;
    fn mul(self, o: Dim) -> Dim {
        Dim {
            m: self.m + o.m,
            l: self.l + o.l,
            t: self.t + o.t,
        }
    }
}

impl core::ops::Div for Dim {
    type Output = Dim;
    fn div(self, o: Dim) -> Dim {
        Dim {
            m: self.m - o.m,
            l: self.l - o.l,
            t: self.t - o.t,
        }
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
        .ok_or_else(|| format!("missing unit in \"{text}\""))?;
    let (num, unit) = (text[..split].trim(), text[split..].trim());
    let value = NumParser {
        s: num.as_bytes(),
        i: 0,
        text: num,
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
}

impl NumParser<'_> {
    fn parse(mut self) -> Result<Rational, String> {
        let v = self.expr()?;
        if self.i != self.s.len() {
            return Err(format!(
                "\"{}\" is not a number (unexpected '{}')",
                self.text, self.s[self.i] as char
            ));
        }
        Ok(v)
    }
    fn overflow(&self) -> String {
        format!("\"{}\" is too long to hold exactly", self.text)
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
                    return Err(format!("\"{}\" divides by zero", self.text));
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
            let e: u32 = self.text[start..self.i]
                .parse()
                .map_err(|_| format!("\"{}\": bad exponent", self.text))?;
            return base.checked_pow(e).ok_or_else(|| self.overflow());
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<Rational, String> {
        if self.s.get(self.i) == Some(&b'(') {
            self.i += 1;
            let v = self.expr()?;
            if self.s.get(self.i) != Some(&b')') {
                return Err(format!("\"{}\": missing ')'", self.text));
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
                "\"{}\" is not a decimal number",
                if t.is_empty() { self.text } else { t }
            )
        })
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
            let (base, exp) = match token.split_once('^') {
                Some((b, e)) => (
                    b,
                    e.parse::<i8>()
                        .map_err(|_| format!("bad exponent \"{e}\" in unit \"{unit}\""))?,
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
                        "unknown unit \"{base}\" in \"{unit}\" (known: kg, m, s, N, J, rad, deg, 1)"
                    ))
                }
            };
            dim = dim.mul(d.pow(exp * sign));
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
    fn names_units() {
        assert_eq!(Dim::FORCE.unit_name(), "N");
        assert_eq!(Dim::MASS_LENGTH.unit_name(), "kg·m");
        assert_eq!(Dim::ACCEL.unit_name(), "m/s^2");
        assert_eq!(Dim::INERTIA.unit_name(), "kg·m^2");
    }
}
