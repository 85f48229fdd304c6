//! The coded quadratic response surface: the type the simulator's fit engine
//! emits and the predictor evaluates.
//!
//! With coded factors `x_1..x_k`, the model is
//!
//! ```text
//! y = b0 + Σ b_i x_i + Σ_{i<j} b_ij x_i x_j + Σ b_ii x_i²
//! ```
//!
//! holding any subset of those terms (a reduced model drops some). Terms are
//! stored in a fixed-capacity list, so a full quadratic in up to
//! [`MAX_FACTORS`] factors fits without allocation.

use serde::{Deserialize, Serialize};

use crate::{CodedFactor, Error, MAX_FACTORS};

/// The most terms a [`CodedQuadratic`] can hold: a full quadratic in
/// [`MAX_FACTORS`] factors (1 + 7 + 21 + 7).
pub const MAX_TERMS: usize = 1 + MAX_FACTORS + MAX_FACTORS * (MAX_FACTORS - 1) / 2 + MAX_FACTORS;

/// One term of a quadratic model, by factor index (0-based, in the model's
/// factor order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Term {
    /// The constant.
    Intercept,
    /// A main effect `x_i`.
    Linear(u8),
    /// A two-factor interaction `x_i x_j`, stored with `i < j`.
    Interaction(u8, u8),
    /// A pure quadratic `x_i²`.
    Square(u8),
}

impl Term {
    /// An interaction with its indices put in order (`i < j`); `None` if `i == j`.
    pub fn interaction(i: u8, j: u8) -> Option<Self> {
        match i.cmp(&j) {
            core::cmp::Ordering::Less => Some(Term::Interaction(i, j)),
            core::cmp::Ordering::Greater => Some(Term::Interaction(j, i)),
            core::cmp::Ordering::Equal => None,
        }
    }

    /// The term's value at the coded point `x` (which must hold every index
    /// the term names; checked by [`CodedQuadratic::new`]).
    #[inline]
    pub fn basis(&self, x: &[f64]) -> f64 {
        match *self {
            Term::Intercept => 1.0,
            Term::Linear(i) => at(x, i),
            Term::Interaction(i, j) => at(x, i) * at(x, j),
            Term::Square(i) => at(x, i) * at(x, i),
        }
    }

    /// The largest factor index the term uses, if any.
    pub fn max_factor(&self) -> Option<u8> {
        match *self {
            Term::Intercept => None,
            Term::Linear(i) | Term::Square(i) => Some(i),
            Term::Interaction(i, j) => Some(i.max(j)),
        }
    }
}

/// `x[i]`, or NaN when `x` is too short (never a panic: a malformed call
/// poisons the result instead).
#[inline]
fn at(x: &[f64], i: u8) -> f64 {
    x.get(i as usize).copied().unwrap_or(f64::NAN)
}

/// Adds `v` to `g[i]` when that slot exists.
#[inline]
fn add_at(g: &mut [f64], i: u8, v: f64) {
    if let Some(s) = g.get_mut(i as usize) {
        *s += v;
    }
}

/// A term with its coefficient (coded units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermCoefficient {
    /// Which term.
    pub term: Term,
    /// Its coefficient in coded units (the response's unit).
    pub value: f64,
}

/// A response surface in coded units, with the coding of each factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CodedQuadratic {
    factors: heapless::Vec<CodedFactor, MAX_FACTORS>,
    terms: heapless::Vec<TermCoefficient, MAX_TERMS>,
}

impl CodedQuadratic {
    /// Builds a model, checking that every term names an existing factor,
    /// that no term appears twice, that interactions are ordered and that
    /// every coefficient is finite.
    pub fn new(factors: &[CodedFactor], terms: &[TermCoefficient]) -> Result<Self, Error> {
        let mut f = heapless::Vec::new();
        for factor in factors {
            f.push(factor.clone()).map_err(|_| Error::Capacity {
                what: "factors",
                capacity: MAX_FACTORS,
            })?;
        }
        let mut t: heapless::Vec<TermCoefficient, MAX_TERMS> = heapless::Vec::new();
        for tc in terms {
            if !tc.value.is_finite() {
                return Err(Error::NonFinite("coefficient"));
            }
            if let Some(k) = tc.term.max_factor() {
                if k as usize >= factors.len() {
                    return Err(Error::InvalidModel("term names a factor the model lacks"));
                }
            }
            if let Term::Interaction(i, j) = tc.term {
                if i >= j {
                    return Err(Error::InvalidModel(
                        "interaction indices must satisfy i < j",
                    ));
                }
            }
            if t.iter().any(|o| o.term == tc.term) {
                return Err(Error::InvalidModel("term listed twice"));
            }
            t.push(*tc).map_err(|_| Error::Capacity {
                what: "terms",
                capacity: MAX_TERMS,
            })?;
        }
        let model = Self {
            factors: f,
            terms: t,
        };
        model.validate()?;
        Ok(model)
    }

    /// Builds a model from parts known to be valid (the generated built-in
    /// coefficient modules). Entries past the fixed capacities are dropped;
    /// callers run [`CodedQuadratic::validate`] in their tests.
    pub(crate) fn from_trusted(factors: &[CodedFactor], terms: &[TermCoefficient]) -> Self {
        let mut f = heapless::Vec::new();
        for factor in factors {
            let _ = f.push(factor.clone());
        }
        let mut t = heapless::Vec::new();
        for tc in terms {
            let _ = t.push(*tc);
        }
        Self {
            factors: f,
            terms: t,
        }
    }

    /// Re-checks the invariants of [`CodedQuadratic::new`] (use after
    /// deserializing, which bypasses the constructor).
    pub fn validate(&self) -> Result<(), Error> {
        for (n, tc) in self.terms.iter().enumerate() {
            if !tc.value.is_finite() {
                return Err(Error::NonFinite("coefficient"));
            }
            if let Some(k) = tc.term.max_factor() {
                if k as usize >= self.factors.len() {
                    return Err(Error::InvalidModel("term names a factor the model lacks"));
                }
            }
            if let Term::Interaction(i, j) = tc.term {
                if i >= j {
                    return Err(Error::InvalidModel(
                        "interaction indices must satisfy i < j",
                    ));
                }
            }
            if self.terms.iter().take(n).any(|o| o.term == tc.term) {
                return Err(Error::InvalidModel("term listed twice"));
            }
        }
        for f in &self.factors {
            if !(f.coding.center.is_finite() && f.coding.half_range.is_finite()) {
                return Err(Error::NonFinite("factor coding"));
            }
            if f.coding.half_range <= 0.0 {
                return Err(Error::InvalidModel("factor half range must be > 0"));
            }
        }
        Ok(())
    }

    /// The factors, in model order.
    pub fn factors(&self) -> &[CodedFactor] {
        &self.factors
    }

    /// The terms with their coded coefficients.
    pub fn terms(&self) -> &[TermCoefficient] {
        &self.terms
    }

    /// The coefficient of `term`, or 0 if the model does not hold it.
    pub fn coefficient(&self, term: Term) -> f64 {
        self.terms
            .iter()
            .find(|t| t.term == term)
            .map_or(0.0, |t| t.value)
    }

    /// Evaluates at a point given in coded units (one value per factor).
    pub fn eval_coded(&self, x: &[f64]) -> Result<f64, Error> {
        if x.len() != self.factors.len() {
            return Err(Error::Arity {
                expected: self.factors.len(),
                got: x.len(),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite("coded input"));
        }
        Ok(self.terms.iter().map(|t| t.value * t.term.basis(x)).sum())
    }

    /// Evaluates at a point given in actual units (one value per factor).
    pub fn eval_actual(&self, actual: &[f64]) -> Result<f64, Error> {
        if actual.len() != self.factors.len() {
            return Err(Error::Arity {
                expected: self.factors.len(),
                got: actual.len(),
            });
        }
        let mut x = [0.0f64; MAX_FACTORS];
        for (slot, (a, f)) in x.iter_mut().zip(actual.iter().zip(self.factors.iter())) {
            if !a.is_finite() {
                return Err(Error::NonFinite("actual input"));
            }
            *slot = f.coding.code(*a);
        }
        self.eval_coded(x.get(..self.factors.len()).unwrap_or(&[]))
    }

    /// The gradient with respect to the coded inputs, written into `grad`
    /// (which must have one slot per factor).
    pub fn gradient_coded(&self, x: &[f64], grad: &mut [f64]) -> Result<(), Error> {
        let k = self.factors.len();
        if x.len() != k || grad.len() != k {
            return Err(Error::Arity {
                expected: k,
                got: x.len().min(grad.len()),
            });
        }
        grad.iter_mut().for_each(|g| *g = 0.0);
        for t in &self.terms {
            match t.term {
                Term::Intercept => {}
                Term::Linear(i) => add_at(grad, i, t.value),
                Term::Interaction(i, j) => {
                    add_at(grad, i, t.value * at(x, j));
                    add_at(grad, j, t.value * at(x, i));
                }
                Term::Square(i) => add_at(grad, i, 2.0 * t.value * at(x, i)),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FactorCoding;

    fn two_factor() -> CodedQuadratic {
        let f = [
            CodedFactor::new("A", FactorCoding::from_range(1.0, 3.0).unwrap()).unwrap(),
            CodedFactor::new("B", FactorCoding::from_range(10.0, 20.0).unwrap()).unwrap(),
        ];
        let t = [
            TermCoefficient {
                term: Term::Intercept,
                value: 5.0,
            },
            TermCoefficient {
                term: Term::Linear(0),
                value: 2.0,
            },
            TermCoefficient {
                term: Term::Interaction(0, 1),
                value: -1.0,
            },
            TermCoefficient {
                term: Term::Square(1),
                value: 0.5,
            },
        ];
        CodedQuadratic::new(&f, &t).unwrap()
    }

    #[test]
    fn evaluates_coded_and_actual_alike() {
        let m = two_factor();
        // coded (1, -1): 5 + 2 + 1 + 0.5
        assert_eq!(m.eval_coded(&[1.0, -1.0]).unwrap(), 8.5);
        assert_eq!(m.eval_actual(&[3.0, 10.0]).unwrap(), 8.5);
    }

    #[test]
    fn gradient_matches_finite_difference() {
        let m = two_factor();
        let x = [0.3, -0.7];
        let mut g = [0.0; 2];
        m.gradient_coded(&x, &mut g).unwrap();
        let h = 1e-6;
        for k in 0..2 {
            let mut xp = x;
            let mut xm = x;
            xp[k] += h;
            xm[k] -= h;
            let fd = (m.eval_coded(&xp).unwrap() - m.eval_coded(&xm).unwrap()) / (2.0 * h);
            assert!((fd - g[k]).abs() < 1e-8, "k={k}: fd {fd} vs {}", g[k]);
        }
    }

    #[test]
    fn rejects_bad_models_and_inputs() {
        let f = [CodedFactor::new("A", FactorCoding::new(0.0, 1.0).unwrap()).unwrap()];
        let bad = [TermCoefficient {
            term: Term::Linear(1),
            value: 1.0,
        }];
        assert!(matches!(
            CodedQuadratic::new(&f, &bad),
            Err(Error::InvalidModel(_))
        ));
        let nan = [TermCoefficient {
            term: Term::Intercept,
            value: f64::NAN,
        }];
        assert!(matches!(
            CodedQuadratic::new(&f, &nan),
            Err(Error::NonFinite(_))
        ));
        let m = two_factor();
        assert!(matches!(m.eval_coded(&[0.0]), Err(Error::Arity { .. })));
        assert!(matches!(
            m.eval_coded(&[f64::NAN, 0.0]),
            Err(Error::NonFinite(_))
        ));
        assert!(FactorCoding::new(1.0, 0.0).is_err());
    }
}
