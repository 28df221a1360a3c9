//! A demand given as a table of samples: `time, y1_ref, y2_ref` (s, m, m), the CSV format the
//! validation's `--csv` option and the `EhaDemand` FMU's `resources/demand.csv` use.
//!
//! Between samples the positions are interpolated linearly, so the velocity is the slope of
//! the segment and the acceleration is zero (a controller with `reference_source = filtered`
//! derives smooth derivatives from the position alone); outside the table the first or last
//! position is held at rest.

use crate::types::{Demand, Vec2};

/// Samples of a two-cylinder position demand, times strictly increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct DemandTable {
    time: Vec<f64>,
    position: Vec<Vec2>,
}

impl DemandTable {
    /// Parses CSV text: `#` comment lines, a header naming the columns `time`, `y1_ref`,
    /// `y2_ref` (any order, extra columns ignored), then at least two rows of finite numbers
    /// with strictly increasing time. Errors name the line.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (_, header) = lines.next().ok_or("empty demand table")?;
        let columns: Vec<&str> = header.split(',').map(str::trim).collect();
        let index = |name: &str| {
            columns.iter().position(|c| *c == name).ok_or_else(|| {
                format!("header '{header}' lacks the column '{name}' (expected time,y1_ref,y2_ref)")
            })
        };
        let idx = [index("time")?, index("y1_ref")?, index("y2_ref")?];
        let mut table = DemandTable {
            time: Vec::new(),
            position: Vec::new(),
        };
        for (line, row) in lines {
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            let mut v = [0.0; 3];
            for (k, &j) in idx.iter().enumerate() {
                v[k] = cells
                    .get(j)
                    .and_then(|c| c.parse::<f64>().ok())
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("line {line}: not a finite number in column {j}"))?;
            }
            if table.time.last().is_some_and(|&t| v[0] <= t) {
                return Err(format!("line {line}: time must be strictly increasing"));
            }
            table.time.push(v[0]);
            table.position.push(Vec2::new(v[1], v[2]));
        }
        if table.time.len() < 2 {
            return Err("a demand table needs at least two samples".to_owned());
        }
        Ok(table)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether the table has no samples (never true for a parsed table).
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The demand at `t` (s): linear interpolation, its slope as velocity, zero acceleration;
    /// held at the end values (at rest) outside the table. No allocation.
    pub fn at(&self, t: f64) -> Demand {
        let n = self.time.len();
        let mut d = Demand::default();
        if n == 0 {
            return d;
        }
        if t <= self.time[0] {
            d.position = self.position[0];
            return d;
        }
        if t >= self.time[n - 1] {
            d.position = self.position[n - 1];
            return d;
        }
        // The segment [time[k], time[k+1]) holding t.
        let k = self.time.partition_point(|&s| s <= t) - 1;
        let (t0, t1) = (self.time[k], self.time[k + 1]);
        let slope = (self.position[k + 1] - self.position[k]) / (t1 - t0);
        d.position = self.position[k] + slope * (t - t0);
        d.velocity = slope;
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "# a comment\nextra,y2_ref,time,y1_ref\n0,0.0,0.0,0.0\n0,-0.02,1.0,0.01\n0,-0.02,2.0,0.01\n";

    #[test]
    fn interpolates_linearly_and_holds_the_ends() {
        let t = DemandTable::parse(TEXT).unwrap();
        assert_eq!(t.len(), 3);
        let d = t.at(0.25);
        assert!((d.position[0] - 0.0025).abs() < 1e-15 && (d.position[1] + 0.005).abs() < 1e-15);
        assert_eq!(d.velocity, Vec2::new(0.01, -0.02));
        assert_eq!(d.acceleration, Vec2::zeros());
        assert_eq!(t.at(1.5).velocity, Vec2::zeros());
        assert_eq!(t.at(-1.0).position, Vec2::zeros());
        assert_eq!(t.at(9.0).position, Vec2::new(0.01, -0.02));
        assert_eq!(t.at(9.0).velocity, Vec2::zeros());
    }

    #[test]
    fn refuses_bad_tables_with_the_line() {
        assert!(DemandTable::parse("").is_err());
        assert!(DemandTable::parse("time,y1_ref\n0,0\n1,0\n")
            .unwrap_err()
            .contains("y2_ref"));
        assert!(DemandTable::parse("time,y1_ref,y2_ref\n0,0,0\n")
            .unwrap_err()
            .contains("two samples"));
        let e = DemandTable::parse("time,y1_ref,y2_ref\n0,0,0\n0,1,1\n").unwrap_err();
        assert!(e.contains("line 3") && e.contains("increasing"), "{e}");
        let e = DemandTable::parse("time,y1_ref,y2_ref\n0,0,0\n1,nan,1\n").unwrap_err();
        assert!(e.contains("line 3"), "{e}");
    }
}
