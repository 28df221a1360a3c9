//! Unit strings → FMI 2.0 `BaseUnit` exponents, so UnitDefinitions are generated from the units
//! the variable table uses and an unknown or misspelt unit is a build-time test failure.
//!
//! Grammar (Modelica style): `unit := product ('/' factor)*`, `product := factor (('.'|'*'|'·')
//! factor)*`, `factor := symbol [integer exponent] | '(' unit ')' | '1'`, e.g. `m3/(s.Pa)`,
//! `N.s/m`, `m/s2`, `kg.m2`, `1/s`.

/// SI base-unit exponents and factor of a unit (`BaseUnit` of FMI 2.0 §2.2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub exp: [i32; 8],
    /// value_SI = factor · value.
    pub factor: f64,
}

/// Names of the exponents of [`BaseUnit::exp`], as the XML attributes spell them.
pub const BASE_UNIT_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

impl BaseUnit {
    const ONE: BaseUnit = BaseUnit {
        exp: [0; 8],
        factor: 1.0,
    };

    fn mul(self, o: BaseUnit, sign: i32) -> BaseUnit {
        let mut exp = self.exp;
        for (e, oe) in exp.iter_mut().zip(o.exp) {
            *e += sign * oe;
        }
        let factor = if sign > 0 {
            self.factor * o.factor
        } else {
            self.factor / o.factor
        };
        BaseUnit { exp, factor }
    }

    fn pow(self, n: i32) -> BaseUnit {
        let mut exp = self.exp;
        for e in exp.iter_mut() {
            *e *= n;
        }
        BaseUnit {
            exp,
            factor: self.factor.powi(n),
        }
    }
}

fn symbol(sym: &str) -> Option<BaseUnit> {
    let e = |kg, m, s, a, k, rad| BaseUnit {
        exp: [kg, m, s, a, k, 0, 0, rad],
        factor: 1.0,
    };
    Some(match sym {
        "kg" => e(1, 0, 0, 0, 0, 0),
        "g" => BaseUnit {
            exp: [1, 0, 0, 0, 0, 0, 0, 0],
            factor: 1e-3,
        },
        "m" => e(0, 1, 0, 0, 0, 0),
        "mm" => BaseUnit {
            exp: [0, 1, 0, 0, 0, 0, 0, 0],
            factor: 1e-3,
        },
        "s" => e(0, 0, 1, 0, 0, 0),
        "A" => e(0, 0, 0, 1, 0, 0),
        "K" => e(0, 0, 0, 0, 1, 0),
        "rad" => e(0, 0, 0, 0, 0, 1),
        "N" => e(1, 1, -2, 0, 0, 0),
        "Pa" => e(1, -1, -2, 0, 0, 0),
        "bar" => BaseUnit {
            exp: [1, -1, -2, 0, 0, 0, 0, 0],
            factor: 1e5,
        },
        "J" => e(1, 2, -2, 0, 0, 0),
        "W" => e(1, 2, -3, 0, 0, 0),
        "V" => e(1, 2, -3, -1, 0, 0),
        "Hz" => e(0, 0, -1, 0, 0, 0),
        "1" => BaseUnit::ONE,
        _ => return None,
    })
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn unit(&mut self) -> Result<BaseUnit, String> {
        let mut u = self.product()?;
        while self.peek() == Some(b'/') {
            self.i += 1;
            u = u.mul(self.factor()?, -1);
        }
        Ok(u)
    }

    fn product(&mut self) -> Result<BaseUnit, String> {
        let mut u = self.factor()?;
        loop {
            match self.peek() {
                Some(b'.') | Some(b'*') => self.i += 1,
                // U+00B7 MIDDLE DOT in UTF-8.
                Some(0xC2) if self.s.get(self.i + 1) == Some(&0xB7) => self.i += 2,
                _ => return Ok(u),
            }
            u = u.mul(self.factor()?, 1);
        }
    }

    fn factor(&mut self) -> Result<BaseUnit, String> {
        if self.peek() == Some(b'(') {
            self.i += 1;
            let u = self.unit()?;
            if self.peek() != Some(b')') {
                return Err("missing ')'".into());
            }
            self.i += 1;
            return Ok(u);
        }
        let start = self.i;
        if self.peek() == Some(b'1') {
            self.i += 1;
            return Ok(BaseUnit::ONE);
        }
        while matches!(self.peek(), Some(c) if c.is_ascii_alphabetic()) {
            self.i += 1;
        }
        let sym = std::str::from_utf8(&self.s[start..self.i]).map_err(|e| e.to_string())?;
        let base = symbol(sym).ok_or_else(|| format!("unknown unit symbol '{sym}'"))?;
        let estart = self.i;
        if self.peek() == Some(b'-') {
            self.i += 1;
        }
        while matches!(self.peek(), Some(c) if c.is_ascii_digit()) {
            self.i += 1;
        }
        if self.i == estart {
            return Ok(base);
        }
        let n: i32 = std::str::from_utf8(&self.s[estart..self.i])
            .ok()
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| format!("bad exponent after '{sym}'"))?;
        Ok(base.pow(n))
    }
}

/// Parses a unit string into base-unit exponents.
pub fn parse(unit: &str) -> Result<BaseUnit, String> {
    if unit.is_empty() {
        return Err("empty unit".into());
    }
    let mut p = Parser {
        s: unit.as_bytes(),
        i: 0,
    };
    let u = p.unit().map_err(|e| format!("unit '{unit}': {e}"))?;
    if p.i != unit.len() {
        return Err(format!("unit '{unit}': unexpected text at byte {}", p.i));
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_units_reduce_to_si_base_units() {
        assert_eq!(parse("V").unwrap().exp, [1, 2, -3, -1, 0, 0, 0, 0]);
        assert_eq!(parse("m3/(s.Pa)").unwrap().exp, [-1, 4, 1, 0, 0, 0, 0, 0]);
        assert_eq!(parse("N.s/m").unwrap().exp, [1, 0, -1, 0, 0, 0, 0, 0]);
        assert_eq!(parse("m/s2").unwrap().exp, [0, 1, -2, 0, 0, 0, 0, 0]);
        assert_eq!(parse("1/s").unwrap().exp, [0, 0, -1, 0, 0, 0, 0, 0]);
        assert_eq!(parse("kg·m2").unwrap().exp, [1, 2, 0, 0, 0, 0, 0, 0]);
        assert_eq!(parse("s-1").unwrap().exp, [0, 0, -1, 0, 0, 0, 0, 0]);
        assert_eq!(parse("bar").unwrap().factor, 1e5);
        assert!(parse("furlong").is_err());
        assert!(parse("m/(s").is_err());
        assert!(parse("m s").is_err());
    }
}
