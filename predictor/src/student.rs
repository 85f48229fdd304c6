//! Student's t quantiles on the device, for the prediction intervals.
//!
//! A two-sided interval at confidence `c` needs `t_{(1+c)/2, ν}`, the
//! quantile of Student's t with `ν` degrees of freedom. The confidence is one
//! of the eight [`Confidence`] levels (the columns of a printed t table), so
//! the quantile needs no special functions on the target:
//!
//! - `ν ≤ 17`: a table of the exact quantiles, rounded to `f32`
//!   (computed with statrs; `tests/tests/predictor_bounds.rs` recomputes
//!   every entry);
//! - `ν ≥ 18`: the Cornish-Fisher expansion of the t quantile in the normal
//!   quantile `z = Φ⁻¹((1+c)/2)` (tabulated per level), Abramowitz & Stegun
//!   26.7.5 through its fifth term:
//!
//! ```text
//! t ≈ z + g1(z)/ν + g2(z)/ν² + g3(z)/ν³ + g4(z)/ν⁴ + g5(z)/ν⁵
//! g1 = (z³ + z)/4
//! g2 = (5z⁵ + 16z³ + 3z)/96
//! g3 = (3z⁷ + 19z⁵ + 17z³ − 15z)/384
//! g4 = (79z⁹ + 776z⁷ + 1482z⁵ − 1920z³ − 945z)/92160
//! g5 = (27z¹¹ + 339z⁹ + 930z⁷ − 1782z⁵ − 765z³ + 17955z)/368640
//! ```
//!
//! **Maximum error** (relative, against statrs's quantile in `f64`): the
//! table is exact to `f32` rounding (≤ 6e-8); the expansion, evaluated in
//! `f32`, is within 7.2e-7 for 18 ≤ ν ≤ 10 000 (worst at ν = 18 and
//! 99.9 %: the truncation after g5; 1.2e-7 or less at 99 % and below), and
//! its truncation error falls as ν⁻⁶ beyond. `tests/tests/predictor_bounds.rs`
//! checks every table entry and the expansion for ν = 18 to 2 000 against
//! statrs.

use crate::real::Real;

/// The confidence level of a two-sided interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Confidence {
    /// 80 %.
    P80 = 0,
    /// 90 %.
    P90 = 1,
    /// 95 %.
    P95 = 2,
    /// 98 %.
    P98 = 3,
    /// 99 %.
    P99 = 4,
    /// 99.5 %.
    P995 = 5,
    /// 99.8 %.
    P998 = 6,
    /// 99.9 %.
    P999 = 7,
}

/// The number of [`Confidence`] levels.
pub const N_CONFIDENCE: usize = 8;

impl Confidence {
    /// Every level, in increasing order (index = `self as usize`).
    pub const ALL: [Confidence; N_CONFIDENCE] = [
        Confidence::P80,
        Confidence::P90,
        Confidence::P95,
        Confidence::P98,
        Confidence::P99,
        Confidence::P995,
        Confidence::P998,
        Confidence::P999,
    ];

    /// The level as a fraction (`0.95` for [`Confidence::P95`]).
    pub fn level(self) -> f64 {
        match self {
            Confidence::P80 => 0.80,
            Confidence::P90 => 0.90,
            Confidence::P95 => 0.95,
            Confidence::P98 => 0.98,
            Confidence::P99 => 0.99,
            Confidence::P995 => 0.995,
            Confidence::P998 => 0.998,
            Confidence::P999 => 0.999,
        }
    }

    /// The level whose fraction is within 1e-9 of `level` (`0.95` →
    /// [`Confidence::P95`]); `None` for any other value.
    pub fn from_level(level: f64) -> Option<Self> {
        Self::ALL
            .iter()
            .copied()
            .find(|c| (c.level() - level).abs() <= 1e-9)
    }

    /// The level with index `i` (`self as usize`); `None` past the last.
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }
}

/// Per level: the normal quantile `z = Φ⁻¹((1 + c)/2)` and the expansion's
/// coefficients `g1(z) ..= g5(z)` (computed in `f64`, rounded to `f32`),
/// so the device evaluates only a polynomial in `1/ν`.
const EXPANSION: [[f32; 6]; N_CONFIDENCE] = [
    [
        1.2815516,
        0.8465848,
        0.5708906,
        0.25851712,
        0.054395836,
        0.0653605,
    ],
    [
        1.6448536, 1.5237691, 1.420203, 0.98300153, 0.43387645, 0.19337049,
    ],
    [
        1.959964, 2.3722713, 2.8224986, 2.5558498, 1.589534, 0.73289824,
    ],
    [2.3263478, 3.7290742, 5.719746, 6.718578, 5.625014, 3.314223],
    [
        2.5758293, 4.916548, 8.834762, 12.144296, 12.054824, 8.456042,
    ],
    [
        2.8070338, 6.231221, 12.850916, 20.220686, 23.15043, 18.90705,
    ],
    [3.0902324, 8.150129, 19.69253, 36.15404, 48.57458, 47.123913],
    [
        3.2905266, 9.729731, 26.13302, 53.168606, 79.365845, 86.214615,
    ],
];

/// The largest ν of the exact table.
const TABLE_DF: usize = 17;

/// `t_{(1+c)/2, ν}` for ν = 1 ..= 17 (rows: the levels), rounded to `f32`.
const TABLE: [[f32; TABLE_DF]; N_CONFIDENCE] = [
    [
        3.0776834, 1.8856181, 1.6377443, 1.5332062, 1.4758841, 1.4397558, 1.4149239, 1.3968153,
        1.3830287, 1.3721837, 1.3634303, 1.3562174, 1.3501713, 1.3450304, 1.3406056, 1.3367572,
        1.3333794,
    ],
    [
        6.3137517, 2.9199855, 2.3533635, 2.131847, 2.0150483, 1.9431803, 1.8945786, 1.8595481,
        1.833113, 1.8124611, 1.7958848, 1.7822876, 1.7709334, 1.7613101, 1.7530503, 1.7458837,
        1.7396067,
    ],
    [
        12.706204, 4.302653, 3.1824462, 2.7764452, 2.570582, 2.4469118, 2.3646243, 2.306004,
        2.2621572, 2.228139, 2.2009852, 2.1788127, 2.1603687, 2.1447866, 2.1314495, 2.1199052,
        2.1098156,
    ],
    [
        31.820517, 6.9645567, 4.540703, 3.7469473, 3.36493, 3.1426685, 2.9979515, 2.8964593,
        2.8214378, 2.7637694, 2.718079, 2.680998, 2.6503088, 2.624494, 2.6024804, 2.5834873,
        2.5669339,
    ],
    [
        63.656742, 9.924843, 5.8409095, 4.604095, 4.032143, 3.707428, 3.4994833, 3.3553874,
        3.2498355, 3.1692727, 3.1058066, 3.0545397, 3.012276, 2.9768426, 2.946713, 2.9207816,
        2.8982306,
    ],
    [
        127.321335, 14.089047, 7.4533186, 5.5975685, 4.7733407, 4.3168273, 4.0293374, 3.8325186,
        3.6896625, 3.581406, 3.4966142, 3.4284441, 3.372468, 3.3256958, 3.2860386, 3.251993,
        3.22245,
    ],
    [
        318.30884, 22.327126, 10.214532, 7.173182, 5.8934298, 5.2076263, 4.78529, 4.500791,
        4.296806, 4.1437006, 4.024701, 3.9296334, 3.8519824, 3.7873902, 3.7328343, 3.6861548,
        3.6457675,
    ],
    [
        636.61926, 31.599054, 12.923979, 8.610302, 6.8688264, 5.958816, 5.4078827, 5.0413055,
        4.7809124, 4.586894, 4.4369793, 4.3177915, 4.220832, 4.1404543, 4.0727654, 4.0149965,
        3.9651263,
    ],
];

/// `t_{(1+c)/2, df}` in `T` (see the module docs); `None` for `df == 0`.
pub fn t_quantile<T: Real>(c: Confidence, df: u32) -> Option<T> {
    let row = c as usize;
    let n = usize::try_from(df).ok()?;
    if n == 0 {
        return None;
    }
    if n <= TABLE_DF {
        let t = TABLE.get(row)?.get(n - 1)?;
        return Some(T::of32(*t));
    }
    let [z, g1, g2, g3, g4, g5] = EXPANSION.get(row)?.map(T::of32);
    // 1/ν through f32 (a hardware conversion on the M4F; exact below 2^24).
    let u = T::ONE / T::of32(df as f32);
    Some(z + u * (g1 + u * (g2 + u * (g3 + u * (g4 + u * g5)))))
}
