//! Rigid aerodynamic coefficient build-up.
//!
//! A coefficient is C = sum_t v_t prod_{f in F_t} x_f, where the term value v_t is a constant or
//! a [`Table`] lookup and F_t its factors (indices into the variable slice x: nondimensional
//! rates, deflections, angles). Forces and moments follow from the six coefficients in the
//! caller (flexair-core) as qbar S C (forces), qbar S c Cm and qbar S b Cl, Cn (moments).

use crate::table::Table;

/// The value part of a term.
#[derive(Debug, Clone, PartialEq)]
pub enum TermValue {
    /// A constant.
    Constant(f64),
    /// A lookup table.
    Table(Table),
}

/// One term: value times the product of factor variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// Constant or table.
    pub value: TermValue,
    /// Indices of the multiplying variables.
    pub factors: Vec<usize>,
}

impl Term {
    /// Evaluate at `vars`.
    #[inline]
    pub fn eval(&self, vars: &[f64]) -> f64 {
        let mut v = match &self.value {
            TermValue::Constant(c) => *c,
            TermValue::Table(t) => t.eval(vars),
        };
        for &f in &self.factors {
            v *= vars[f];
        }
        v
    }
}

/// A sum of terms.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Coefficient {
    /// The terms.
    pub terms: Vec<Term>,
}

impl Coefficient {
    /// Evaluate at `vars`.
    #[inline]
    pub fn eval(&self, vars: &[f64]) -> f64 {
        self.terms.iter().map(|t| t.eval(vars)).sum()
    }
}

/// Six coefficients: three forces (in the caller's chosen axes) and three body moments
/// (roll, pitch, yaw), built from [`Coefficient`]s by [`BuildUp::new`].
///
/// The terms of all six are stored flat, in one block: each term holds its constant or the
/// index of its table, and its factors (up to two in the term, more as a range of one shared
/// list), so that an evaluation walks contiguous arrays (terms, table headers) instead of one
/// allocation per term and per factor list. The sums run in the order of the terms, as [`Coefficient::eval`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BuildUp {
    /// The terms of force0, force1, force2, Cl, Cm, Cn, one after the other.
    terms: Vec<FlatTerm>,
    /// End of each coefficient's terms in `terms`.
    ends: [usize; 6],
    /// The factors of the terms with more than two.
    factors: Vec<usize>,
    /// The tables of all terms.
    tables: Vec<Table>,
}

/// A term of [`BuildUp`]: its value and its factors.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FlatTerm {
    value: FlatValue,
    factors: Factors,
}

/// The factors of a term: none, one or two held in the term (most terms), more as a range of
/// [`BuildUp::factors`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Factors {
    None,
    One(usize),
    Two(usize, usize),
    More(usize, usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum FlatValue {
    Constant(f64),
    Table(usize),
}

impl BuildUp {
    /// The build-up of three force coefficients (CL, CD, CY in wind axes or CX, CY, CZ in body
    /// axes, as the caller defines) and the moment coefficients Cl, Cm, Cn.
    pub fn new(forces: [Coefficient; 3], moments: [Coefficient; 3]) -> Self {
        let mut b = Self::default();
        for (c, coef) in forces.into_iter().chain(moments).enumerate() {
            for t in coef.terms {
                let start = b.factors.len();
                let value = match t.value {
                    TermValue::Constant(v) => FlatValue::Constant(v),
                    TermValue::Table(table) => {
                        b.tables.push(table);
                        FlatValue::Table(b.tables.len() - 1)
                    }
                };
                let factors = match t.factors[..] {
                    [] => Factors::None,
                    [a] => Factors::One(a),
                    [a, c] => Factors::Two(a, c),
                    _ => {
                        b.factors.extend_from_slice(&t.factors);
                        Factors::More(start, b.factors.len())
                    }
                };
                b.terms.push(FlatTerm { value, factors });
            }
            b.ends[c] = b.terms.len();
        }
        b
    }

    /// Number of terms of all six coefficients.
    pub fn n_terms(&self) -> usize {
        self.terms.len()
    }

    #[inline]
    fn term(&self, t: &FlatTerm, vars: &[f64]) -> f64 {
        let v = match t.value {
            FlatValue::Constant(c) => c,
            FlatValue::Table(i) => self.tables[i].eval(vars),
        };
        // Multiplied in the order of the factors, as `Term::eval`.
        match t.factors {
            Factors::None => v,
            Factors::One(a) => v * vars[a],
            Factors::Two(a, b) => v * vars[a] * vars[b],
            Factors::More(s, e) => self.factors[s..e].iter().fold(v, |v, &f| v * vars[f]),
        }
    }

    /// Evaluate all six coefficients into `out` = [force0, force1, force2, Cl, Cm, Cn].
    #[inline]
    pub fn eval(&self, vars: &[f64], out: &mut [f64; 6]) {
        let mut start = 0;
        for (o, &end) in out.iter_mut().zip(&self.ends) {
            *o = self.terms[start..end]
                .iter()
                .map(|t| self.term(t, vars))
                .sum();
            start = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Extrapolation;

    /// The flat form sums the same terms in the same order as the coefficients it was built
    /// from: bit-identical to [`Coefficient::eval`] (an independent evaluation of each term).
    #[test]
    fn the_flat_form_equals_the_coefficients_bit_for_bit() {
        let table = |vars: &[usize], n: usize| {
            let bps: Vec<Vec<f64>> = vars
                .iter()
                .map(|_| (0..n).map(|i| -0.2 + 0.15 * i as f64).collect())
                .collect();
            let m = bps.iter().map(Vec::len).product::<usize>();
            let values = (0..m).map(|i| (i as f64 * 0.37).sin()).collect();
            Table::new(vars, bps, values, Extrapolation::Linear).unwrap()
        };
        let term = |value, factors: &[usize]| Term {
            value,
            factors: factors.to_vec(),
        };
        let coefs = [
            vec![
                term(TermValue::Constant(0.1), &[]),
                term(TermValue::Table(table(&[0], 5)), &[]),
                term(TermValue::Constant(4.2), &[2, 3]),
            ],
            vec![term(TermValue::Table(table(&[0, 1], 4)), &[1])],
            vec![],
            vec![term(TermValue::Table(table(&[0, 1, 2], 3)), &[3, 3])],
            vec![
                term(TermValue::Constant(-0.5), &[0]),
                term(TermValue::Constant(1e-3), &[1, 2, 3]),
            ],
            vec![term(TermValue::Table(table(&[2], 2)), &[0])],
        ]
        .map(|terms| Coefficient { terms });
        let [f0, f1, f2, m0, m1, m2] = coefs.clone();
        let b = BuildUp::new([f0, f1, f2], [m0, m1, m2]);
        assert_eq!(b.n_terms(), 8);
        for k in 0..50 {
            let x = k as f64 * 0.61;
            let vars = [
                0.3 * x.sin(),
                0.25 * (1.3 * x).cos(),
                -0.1 + 0.02 * x,
                x.cos(),
            ];
            let mut out = [0.0; 6];
            b.eval(&vars, &mut out);
            for (c, o) in coefs.iter().zip(out) {
                assert_eq!(c.eval(&vars).to_bits(), o.to_bits(), "at {vars:?}");
            }
        }
    }
}
