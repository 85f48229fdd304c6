//! Model terms: which columns the model matrix holds, and their names.
//!
//! Terms are the predictor's [`Term`] (factor indices in the model's factor
//! order). Names follow the JSON schema: `intercept`, `A`, `A*B`, `A^2`, with
//! factor names as given. The canonical order is intercept, main effects,
//! interactions (`A*B`, `A*C`, ..., `B*C`, ...), then squares.

use fertibond_predictor::Term;

use super::error::FitError;

/// Which terms a model holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelKind {
    /// Intercept and main effects (a first-order model, as for Plackett-Burman).
    Linear,
    /// Main effects and all two-factor interactions.
    Interactions,
    /// The full second-order model: main effects, interactions and squares.
    Quadratic,
    /// An explicit term list (the intercept is added if missing).
    Terms(Vec<Term>),
}

impl ModelKind {
    /// The model's terms for `k` factors, intercept first, in canonical order.
    pub fn terms(&self, k: usize) -> Result<Vec<Term>, FitError> {
        if k == 0 {
            return Err(FitError::InvalidModel(
                "a model needs at least one factor".into(),
            ));
        }
        if k > u8::MAX as usize {
            return Err(FitError::InvalidModel(format!(
                "{k} factors: at most 255 are supported"
            )));
        }
        let k8 = k as u8;
        let mut t = vec![Term::Intercept];
        t.extend((0..k8).map(Term::Linear));
        match self {
            ModelKind::Linear => {}
            ModelKind::Interactions | ModelKind::Quadratic => {
                for i in 0..k8 {
                    for j in i + 1..k8 {
                        t.push(Term::Interaction(i, j));
                    }
                }
                if *self == ModelKind::Quadratic {
                    t.extend((0..k8).map(Term::Square));
                }
            }
            ModelKind::Terms(list) => {
                t = vec![Term::Intercept];
                for term in list {
                    if let Some(m) = term.max_factor() {
                        if m as usize >= k {
                            return Err(FitError::InvalidModel(format!(
                                "term {term:?} names factor index {m}, but there are only {k} factors"
                            )));
                        }
                    }
                    let term = match *term {
                        Term::Interaction(i, j) => Term::interaction(i, j).ok_or_else(|| {
                            FitError::InvalidModel(format!(
                                "interaction of factor {i} with itself: use a square term"
                            ))
                        })?,
                        other => other,
                    };
                    if t.contains(&term) {
                        if term == Term::Intercept {
                            continue;
                        }
                        return Err(FitError::InvalidModel(format!(
                            "term {term:?} listed twice"
                        )));
                    }
                    t.push(term);
                }
                sort_canonical(&mut t);
            }
        }
        Ok(t)
    }
}

/// Sorts terms in canonical order: intercept, linear, interactions, squares.
pub fn sort_canonical(t: &mut [Term]) {
    t.sort_by_key(|term| match *term {
        Term::Intercept => (0, 0, 0),
        Term::Linear(i) => (1, i, 0),
        Term::Interaction(i, j) => (2, i, j),
        Term::Square(i) => (3, i, 0),
    });
}

/// The term's name with the given factor names (`intercept`, `A`, `A*B`, `A^2`).
pub fn term_name(term: Term, names: &[String]) -> String {
    let n = |i: u8| {
        names
            .get(i as usize)
            .map_or_else(|| format!("x{i}"), |s| s.clone())
    };
    match term {
        Term::Intercept => "intercept".to_string(),
        Term::Linear(i) => n(i),
        Term::Interaction(i, j) => format!("{}*{}", n(i), n(j)),
        Term::Square(i) => format!("{}^2", n(i)),
    }
}

/// Parses a term name (`intercept`, `A`, `A*B`, `A^2`; also `AB` and `A2`
/// when factor names are single characters) against the factor names.
pub fn parse_term(s: &str, names: &[String]) -> Result<Term, FitError> {
    let s = s.trim();
    let idx = |f: &str| -> Result<u8, FitError> {
        names
            .iter()
            .position(|n| n == f.trim())
            .map(|i| i as u8)
            .ok_or_else(|| {
                FitError::InvalidModel(format!(
                    "term `{s}` names factor `{f}`, which is not one of {}",
                    names.join(", ")
                ))
            })
    };
    if s.eq_ignore_ascii_case("intercept") || s == "1" {
        return Ok(Term::Intercept);
    }
    if let Some((a, b)) = s.split_once('*') {
        let (i, j) = (idx(a)?, idx(b)?);
        return Term::interaction(i, j).ok_or_else(|| {
            FitError::InvalidModel(format!("term `{s}`: write a square as `{a}^2`"))
        });
    }
    if let Some(a) = s.strip_suffix("^2") {
        return Ok(Term::Square(idx(a)?));
    }
    if let Ok(i) = idx(s) {
        return Ok(Term::Linear(i));
    }
    let c: Vec<char> = s.chars().collect();
    if c.len() == 2 {
        let (a, b) = (c[0].to_string(), c[1].to_string());
        if b == "2" {
            return Ok(Term::Square(idx(&a)?));
        }
        let (i, j) = (idx(&a)?, idx(&b)?);
        return Term::interaction(i, j)
            .ok_or_else(|| FitError::InvalidModel(format!("term `{s}` repeats a factor")));
    }
    Err(FitError::InvalidModel(format!(
        "cannot read term `{s}` (expected intercept, A, A*B or A^2 with factors {})",
        names.join(", ")
    )))
}

/// Whether `parent` is contained in `child` (hierarchy: `A` is a parent of
/// `A*B` and `A^2`; the intercept is a parent of everything).
pub fn is_parent(parent: Term, child: Term) -> bool {
    if parent == child {
        return false;
    }
    match (parent, child) {
        (Term::Intercept, _) => true,
        (Term::Linear(i), Term::Interaction(a, b)) => i == a || i == b,
        (Term::Linear(i), Term::Square(a)) => i == a,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_names() {
        assert_eq!(ModelKind::Linear.terms(5).unwrap().len(), 6);
        assert_eq!(ModelKind::Interactions.terms(4).unwrap().len(), 11);
        let q = ModelKind::Quadratic.terms(4).unwrap();
        assert_eq!(q.len(), 15);
        let names: Vec<String> = ["A", "B", "D", "E"].iter().map(|s| s.to_string()).collect();
        let n: Vec<String> = q.iter().map(|&t| term_name(t, &names)).collect();
        assert_eq!(n[0], "intercept");
        assert_eq!(n[5], "A*B");
        assert_eq!(n[14], "E^2");
        for (t, s) in q.iter().zip(&n) {
            assert_eq!(parse_term(s, &names).unwrap(), *t);
        }
        assert_eq!(parse_term("BD", &names).unwrap(), Term::Interaction(1, 2));
        assert_eq!(parse_term("D2", &names).unwrap(), Term::Square(2));
        assert!(parse_term("C", &names).is_err());
    }
}
