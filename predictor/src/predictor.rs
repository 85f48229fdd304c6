//! The compiled chain: moisture → maximum load → bonding parameters →
//! displacement at peak and spreader limits.

use crate::hertz;
use crate::inverse::Inverse;
use crate::pchip::Pchip;
use crate::real::{clamp, Real};
use crate::set::{CoefficientSet, InverseMode, N_PARAMS};
use crate::student::Confidence;
use crate::surface::Surface;
use crate::uncertainty::{basis1, basis4, Interval};
use crate::{Error, Term};

/// The spreader the guidance is computed for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpreaderGeometry {
    /// Radius at which pellets meet the vanes, m (typical: 0.05-0.15).
    pub vane_entry_radius_m: f32,
    /// Safety factor on the impact speed, - (≥ 1; typical: 1.5).
    pub safety_factor: f32,
}

/// What one evaluation of the chain produced (`T = f32` on the firmware).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PredictionOf<T> {
    /// Predicted maximum (crushing) load at this moisture, N (moisture model).
    pub max_load_n: T,
    /// Bond normal stiffness per unit area A, N/m³.
    pub a_n_per_m3: T,
    /// Bond tangential stiffness per unit area B, N/m³.
    pub b_n_per_m3: T,
    /// Critical normal stress C (fixed), Pa.
    pub c_pa: T,
    /// Critical tangential stress D, Pa.
    pub d_pa: T,
    /// Bond radius E, mm.
    pub e_mm: T,
    /// Y1 at the parameters: displacement at peak load, mm.
    pub displacement_at_peak_mm: T,
    /// Y2 at the parameters, N (equals `max_load_n` within 0.05 N in
    /// [`InverseMode::MinimumDistance`] unless the target was clamped).
    pub surface_load_n: T,
    /// The impact speed at which a pellet reaches `max_load_n` on a steel
    /// vane (Hertz), m/s; no safety factor.
    pub impact_speed_limit_m_per_s: T,
    /// The highest disc speed for the given entry radius and safety factor,
    /// rpm.
    pub disc_speed_limit_rpm: T,
}

/// The `f32` prediction the firmware uses.
pub type Prediction = PredictionOf<f32>;

/// Two-sided prediction bounds at one confidence level (see
/// [`PredictorOf::predict_bounds`]; `T = f32` on the firmware).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundsOf<T> {
    /// The confidence level of every bound.
    pub confidence: Confidence,
    /// Lower bound of a new pellet's crushing load at this moisture, N
    /// (the moisture line's prediction interval).
    pub max_load_lower_n: T,
    /// Upper bound of the same, N.
    pub max_load_upper_n: T,
    /// The disc-speed limit at [`BoundsOf::max_load_lower_n`], rpm: the
    /// conservative limit (0 when that bound is not positive).
    pub disc_speed_limit_lower_rpm: T,
    /// The disc-speed limit at [`BoundsOf::max_load_upper_n`], rpm.
    pub disc_speed_limit_upper_rpm: T,
    /// Lower bound of the Y2 a new DEM run gives at the returned bonding
    /// parameters, N (the Y2 surface's prediction interval); NaN when the
    /// set carries no surface interval.
    pub surface_load_lower_n: T,
    /// Upper bound of the same, N (NaN likewise).
    pub surface_load_upper_n: T,
}

/// The `f32` bounds the firmware uses.
pub type Bounds = BoundsOf<f32>;

/// What [`PredictorOf::predict_saturating`] had to clamp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Saturation {
    /// The moisture was NaN or infinite and was replaced by the conservative
    /// end of its range (the one with the lower crushing load).
    pub moisture_non_finite: bool,
    /// The moisture was clamped into its validity range.
    pub moisture_clamped: bool,
    /// The target load was outside the reachable range and was clamped.
    pub target_clamped: bool,
    /// The geometry was non-finite or out of range and was clamped (NaN
    /// radius → largest, NaN safety factor → largest: the slowest disc).
    pub geometry_clamped: bool,
}

impl Saturation {
    /// Whether anything was clamped.
    pub fn any(&self) -> bool {
        self.moisture_non_finite
            || self.moisture_clamped
            || self.target_clamped
            || self.geometry_clamped
    }
}

/// The compiled chain, generic in its float type: [`Predictor`] (`f32`) runs
/// on the firmware, [`ReferencePredictor`] (`f64`) is the reference the tests
/// compare it with. Both run the same code.
///
/// It is large (1.9 KB in `f32`): pass it by reference, and copy it with
/// [`PredictorOf::copy_from`] where the stack is small.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictorOf<T> {
    m_range: (T, T),
    m_center: T,
    m_inv_half: T,
    m_c0: T,
    m_c1: T,
    m_c2: T,
    conservative_moisture: T,
    y2: Surface<T>,
    y1: Surface<T>,
    center: [T; N_PARAMS],
    half: [T; N_PARAMS],
    c_pa: T,
    inverse: Inverse<T>,
    table: Pchip<T>,
    mode: InverseMode,
    speed_k: T,
    radius: (T, T),
    safety: (T, T),
    m_interval: Interval<T, 3>,
    y2_interval: Interval<T, 15>,
}

/// The `f32` chain that runs on the firmware.
pub type Predictor = PredictorOf<f32>;
/// The same chain in `f64`: the numerical reference.
pub type ReferencePredictor = PredictorOf<f64>;

fn finite<T: Real>(v: f64, what: &'static str) -> Result<T, Error> {
    let t = T::of(v);
    if t.finite() {
        Ok(t)
    } else {
        Err(Error::NonFinite(what))
    }
}

fn in_range<T: Real>(v: T, lo: T, hi: T, what: &'static str) -> Result<T, Error> {
    if !v.finite() {
        return Err(Error::NonFinite(what));
    }
    if v < lo || v > hi {
        return Err(Error::OutOfRange {
            what,
            value: v.f64(),
            min: lo.f64(),
            max: hi.f64(),
        });
    }
    Ok(v)
}

impl<T: Real> PredictorOf<T> {
    /// Validates `set` and compiles it in `T`: dense surfaces, the inverse
    /// path (refused only if Y2's gradient vanishes at the anchor), the PCHIP
    /// slopes (refused if a knot lies outside the design box) and the Hertz
    /// constant (refused if it overflows `T`). Returns the predictor by
    /// value; [`PredictorOf::compile_into`] does the same into caller-owned
    /// storage.
    pub fn new(set: &CoefficientSet) -> Result<Self, Error> {
        let mut p = Self::unloaded();
        p.compile_into(set)?;
        Ok(p)
    }

    /// A predictor with no coefficient set: storage for
    /// [`PredictorOf::compile_into`] (a `const fn`, so firmware can keep it
    /// in a `static` instead of building the 1.9 KB value on the stack).
    /// Until a set is compiled into it, [`PredictorOf::predict`] rejects
    /// every moisture ([`Error::OutOfRange`] with the empty range
    /// `[+∞, 0]`, or [`Error::NonFinite`]), [`PredictorOf::max_load_n`]
    /// likewise, and [`PredictorOf::predict_saturating`] returns a zero
    /// load and a zero disc-speed limit.
    pub const fn unloaded() -> Self {
        Self {
            m_range: (T::INFINITY, T::ZERO),
            m_center: T::ZERO,
            m_inv_half: T::ZERO,
            m_c0: T::ZERO,
            m_c1: T::ZERO,
            m_c2: T::ZERO,
            conservative_moisture: T::ZERO,
            y2: Surface::zero(),
            y1: Surface::zero(),
            center: [T::ZERO; N_PARAMS],
            half: [T::ZERO; N_PARAMS],
            c_pa: T::ZERO,
            inverse: Inverse::empty(),
            table: Pchip::empty(),
            mode: InverseMode::MinimumDistance,
            speed_k: T::ZERO,
            radius: (T::ONE, T::ONE),
            safety: (T::ONE, T::ONE),
            m_interval: Interval::none(),
            y2_interval: Interval::none(),
        }
    }

    /// [`PredictorOf::new`] into `self`: validates `set` and compiles it
    /// field by field where `self` lies, so no second predictor (1.9 KB in
    /// `f32`) is built on the stack. On `Ok`, `self` equals
    /// `PredictorOf::new(set)?`. On `Err`, `self` holds unspecified (but
    /// memory-safe) contents: compile into a candidate and keep the active
    /// predictor until this succeeds.
    pub fn compile_into(&mut self, set: &CoefficientSet) -> Result<(), Error> {
        set.validate()?;
        let mf = set
            .moisture_load
            .factors()
            .first()
            .ok_or(Error::InvalidModel("moisture model has no factor"))?;
        let c0 = set.moisture_load.coefficient(Term::Intercept);
        let c1 = set.moisture_load.coefficient(Term::Linear(0));
        let c2 = set.moisture_load.coefficient(Term::Square(0));
        let r = set.moisture_range_pct;
        if c1 == 0.0 && c2 == 0.0 {
            return Err(Error::InvalidModel("moisture model has zero slope"));
        }
        for ((c, h), f) in self
            .center
            .iter_mut()
            .zip(self.half.iter_mut())
            .zip(set.max_load.factors())
        {
            *c = finite(f.coding.center, "factor centre")?;
            *h = finite(f.coding.half_range, "factor half range")?;
        }
        let g = &set.geometry_limits;
        self.y2 = Surface::compile(&set.max_load)?;
        self.m_range = (
            finite(r.min, "moisture range")?,
            finite(r.max, "moisture range")?,
        );
        self.m_center = finite(mf.coding.center, "moisture centre")?;
        self.m_inv_half = T::ONE / finite::<T>(mf.coding.half_range, "moisture half range")?;
        self.m_c0 = finite(c0, "moisture intercept")?;
        self.m_c1 = finite(c1, "moisture slope")?;
        self.m_c2 = finite(c2, "moisture square")?;
        // The conservative moisture (where a NaN reading goes) gives the
        // smallest load over the range: an end, or a quadratic's vertex
        // (computed in `T`: no soft-float f64 in the firmware).
        let (lo, hi) = self.m_range;
        let mut conservative = if self.load_unchecked(hi) <= self.load_unchecked(lo) {
            hi
        } else {
            lo
        };
        if self.m_c2 > T::ZERO {
            let vertex = self.m_center - self.m_c1 / (self.m_c2 + self.m_c2) / self.m_inv_half;
            if vertex > lo
                && vertex < hi
                && self.load_unchecked(vertex) < self.load_unchecked(conservative)
            {
                conservative = vertex;
            }
        }
        self.conservative_moisture = conservative;
        self.y1 = Surface::compile(&set.displacement)?;
        self.c_pa = finite(set.fixed_c_pa, "fixed C")?;
        self.mode = set.inverse.default_mode;
        self.speed_k = hertz::speed_constant(&set.pellet, &set.vane)?;
        self.radius = (
            finite(g.entry_radius_m.min, "entry radius range")?,
            finite(g.entry_radius_m.max, "entry radius range")?,
        );
        self.safety = (
            finite(g.safety_factor.min, "safety factor range")?,
            finite(g.safety_factor.max, "safety factor range")?,
        );
        // The path and the table (over 1.5 KB together) are built in place.
        self.inverse
            .compile_into(&self.y2, &set.inverse.anchor_coded)?;
        self.table
            .compile_into(&set.table, set.max_load.factors())?;
        let u = &set.uncertainty;
        self.m_interval
            .compile_into(&u.moisture_load, "moisture-line interval")?;
        self.y2_interval
            .compile_into(&u.max_load, "Y2 surface interval")?;
        if set.inverse.default_mode == InverseMode::Table9 && self.table.n < 2 {
            return Err(Error::InvalidModel(
                "Table-9 mode selected but the set has no table",
            ));
        }
        Ok(())
    }

    /// Copies `other` into `self` field by field, in place: unlike
    /// `self.clone_from(other)` (which may build the whole predictor as a
    /// temporary on the stack first), nothing of the predictor's size is
    /// put on the stack. Afterwards `*self == *other`.
    pub fn copy_from(&mut self, other: &Self) {
        self.m_range = other.m_range;
        self.m_center = other.m_center;
        self.m_inv_half = other.m_inv_half;
        self.m_c0 = other.m_c0;
        self.m_c1 = other.m_c1;
        self.m_c2 = other.m_c2;
        self.conservative_moisture = other.conservative_moisture;
        self.y2 = other.y2;
        self.y1 = other.y1;
        self.center = other.center;
        self.half = other.half;
        self.c_pa = other.c_pa;
        self.inverse = other.inverse;
        self.table = other.table;
        self.mode = other.mode;
        self.speed_k = other.speed_k;
        self.radius = other.radius;
        self.safety = other.safety;
        self.m_interval = other.m_interval;
        self.y2_interval = other.y2_interval;
    }

    /// Sets the inverse mode in place ([`PredictorOf::with_mode`] without
    /// moving the predictor). [`InverseMode::Table9`] needs a set with a
    /// knot table; on `Err` the mode is unchanged.
    pub fn set_mode(&mut self, mode: InverseMode) -> Result<(), Error> {
        if mode == InverseMode::Table9 && self.table.n < 2 {
            return Err(Error::InvalidModel(
                "Table-9 mode needs a set with a knot table",
            ));
        }
        self.mode = mode;
        Ok(())
    }

    /// The same predictor in another inverse mode. [`InverseMode::Table9`]
    /// needs a set with a knot table.
    pub fn with_mode(mut self, mode: InverseMode) -> Result<Self, Error> {
        if mode == InverseMode::Table9 && self.table.n < 2 {
            return Err(Error::InvalidModel(
                "Table-9 mode needs a set with a knot table",
            ));
        }
        self.mode = mode;
        Ok(self)
    }

    /// The active inverse mode.
    pub fn mode(&self) -> InverseMode {
        self.mode
    }

    /// The moisture validity range, %.
    pub fn moisture_range_pct(&self) -> (T, T) {
        self.m_range
    }

    /// The moisture of the smallest load over the validity range, %: an end,
    /// or the vertex of a convex moisture model (a square term) inside the
    /// range. A non-finite moisture saturates to it
    /// ([`Saturation::moisture_non_finite`]); the disc-speed limit grows
    /// with the load, so the smallest limit over the range lies there too.
    pub fn smallest_load_moisture_pct(&self) -> T {
        self.conservative_moisture
    }

    /// The loads the minimum-distance inverse reaches inside the box, N.
    pub fn reachable_load_n(&self) -> (T, T) {
        self.inverse.reachable()
    }

    /// Maximum load from moisture (Eq. 12 form, or with a square term), N;
    /// checks the range.
    pub fn max_load_n(&self, moisture_pct: T) -> Result<T, Error> {
        let m = in_range(moisture_pct, self.m_range.0, self.m_range.1, "moisture")?;
        Ok(self.load_unchecked(m))
    }

    fn load_unchecked(&self, m: T) -> T {
        // The linear term keeps its original operation order, and a linear
        // set's square term is 0: adding it leaves a linear set's bits.
        let x = (m - self.m_center) * self.m_inv_half;
        self.m_c0 + self.m_c1 * (m - self.m_center) * self.m_inv_half + self.m_c2 * x * x
    }

    /// The coded bonding parameters whose Y2 equals `target_n` (minimum-
    /// distance rule), or [`Error::Infeasible`].
    pub fn parameters_for_load(&self, target_n: T) -> Result<[T; N_PARAMS], Error> {
        if !target_n.finite() {
            return Err(Error::NonFinite("target load"));
        }
        self.inverse.solve(target_n)
    }

    /// Y2 (N) at coded parameters `x` (clamped into the box).
    pub fn surface_load_n(&self, x: &[T; N_PARAMS]) -> T {
        self.y2.eval(&clamp_box(x))
    }

    /// Y1 (mm) at coded parameters `x` (clamped into the box).
    pub fn surface_displacement_mm(&self, x: &[T; N_PARAMS]) -> T {
        self.y1.eval(&clamp_box(x))
    }

    /// Evaluates the whole chain. Errors: [`Error::NonFinite`] or
    /// [`Error::OutOfRange`] for a bad moisture or geometry,
    /// [`Error::Infeasible`] when the moisture asks for a load the box cannot
    /// reach (minimum-distance mode).
    pub fn predict(
        &self,
        moisture_pct: T,
        spreader: &SpreaderGeometry,
    ) -> Result<PredictionOf<T>, Error> {
        self.predict_coded(moisture_pct, spreader)
            .map(|(p, _, _)| p)
    }

    /// [`PredictorOf::predict`], the coded parameters behind it and the
    /// checked geometry (radius, safety factor).
    #[allow(clippy::type_complexity)]
    fn predict_coded(
        &self,
        moisture_pct: T,
        spreader: &SpreaderGeometry,
    ) -> Result<(PredictionOf<T>, [T; N_PARAMS], (T, T)), Error> {
        let m = in_range(moisture_pct, self.m_range.0, self.m_range.1, "moisture")?;
        let (r, s) = self.geometry(spreader)?;
        let load = self.load_unchecked(m);
        let x = match self.mode {
            InverseMode::MinimumDistance => self.inverse.solve(load)?,
            InverseMode::Table9 => self
                .table
                .eval(m)
                .ok_or(Error::InvalidModel("Table-9 mode needs a knot table"))?,
        };
        Ok((self.finish(load, &x, r, s), x, (r, s)))
    }

    /// Evaluates the chain without failing: a bad moisture, an unreachable
    /// target or a bad geometry is clamped (see [`Saturation`]) and reported.
    pub fn predict_saturating(
        &self,
        moisture_pct: T,
        spreader: &SpreaderGeometry,
    ) -> (PredictionOf<T>, Saturation) {
        let mut sat = Saturation::default();
        let m = if moisture_pct.finite() {
            let c = clamp(moisture_pct, self.m_range.0, self.m_range.1);
            sat.moisture_clamped = c != moisture_pct;
            c
        } else {
            sat.moisture_non_finite = true;
            self.conservative_moisture
        };
        let r_in = T::of32(spreader.vane_entry_radius_m);
        let s_in = T::of32(spreader.safety_factor);
        // NaN maps to the end that gives the slowest disc.
        let r = if r_in.finite() {
            clamp(r_in, self.radius.0, self.radius.1)
        } else {
            self.radius.1
        };
        let s = if s_in.finite() {
            clamp(s_in, self.safety.0, self.safety.1)
        } else {
            self.safety.1
        };
        sat.geometry_clamped = r != r_in || s != s_in;
        let load = self.load_unchecked(m);
        let x = match self.mode {
            InverseMode::MinimumDistance => {
                let (x, c) = self.inverse.solve_saturating(load);
                sat.target_clamped = c;
                x
            }
            InverseMode::Table9 => self.table.eval(m).unwrap_or(self.inverse.x0),
        };
        (self.finish(load, &x, r, s), sat)
    }

    /// Whether the set carries the moisture line's interval (what
    /// [`PredictorOf::load_bounds_n`] and the conservative disc limit need)
    /// and the Y2 surface's.
    pub fn has_bounds(&self) -> (bool, bool) {
        (self.m_interval.present, self.y2_interval.present)
    }

    /// The prediction interval of a new pellet's crushing load at
    /// `moisture_pct` (checked like [`PredictorOf::predict`]), N:
    /// `ŷ ± t sqrt(MSE (1 + x0ᵀ C x0))` of the moisture line
    /// ([`crate::uncertainty`]). [`Error::NoUncertainty`] when the set
    /// carries no moisture-line interval.
    pub fn load_bounds_n(&self, moisture_pct: T, confidence: Confidence) -> Result<(T, T), Error> {
        let m = in_range(moisture_pct, self.m_range.0, self.m_range.1, "moisture")?;
        self.load_bounds_unchecked(m, confidence)
    }

    fn load_bounds_unchecked(&self, m: T, confidence: Confidence) -> Result<(T, T), Error> {
        let load = self.load_unchecked(m);
        let x = (m - self.m_center) * self.m_inv_half;
        let h = self
            .m_interval
            .half_width(&basis1(x), confidence)
            .ok_or(Error::NoUncertainty("moisture-line"))?;
        Ok((load - h, load + h))
    }

    /// The disc-speed limit at the lower bound of the crushing load
    /// ([`PredictorOf::load_bounds_n`]), rpm: the conservative limit a
    /// controller runs on. Checks moisture and geometry like
    /// [`PredictorOf::predict`]; 0 rpm when the lower bound is not
    /// positive.
    pub fn conservative_disc_limit_rpm(
        &self,
        moisture_pct: T,
        spreader: &SpreaderGeometry,
        confidence: Confidence,
    ) -> Result<T, Error> {
        let (r, s) = self.geometry(spreader)?;
        let (lo, _) = self.load_bounds_n(moisture_pct, confidence)?;
        Ok(self.disc_limit(lo, r, s))
    }

    /// The smallest lower load bound over the moisture range, N, and the
    /// moisture where it lies: what a controller's fallback must not exceed
    /// when it runs on the lower bound. For a line the bound
    /// `ŷ(x) − k sqrt(1 + h(x))` is concave in the moisture (`ŷ` linear,
    /// `sqrt(1 + h)` convex for a positive-definite `C`), so the minimum is
    /// at an end of the range: exact. With a square term the ends, the
    /// point line's conservative moisture and 31 interior points are
    /// compared.
    pub fn lowest_load_bound_n(&self, confidence: Confidence) -> Result<(T, T), Error> {
        let (lo, hi) = self.m_range;
        let mut best = (T::INFINITY, lo);
        let mut consider = |m: T| -> Result<(), Error> {
            let (b, _) = self.load_bounds_unchecked(m, confidence)?;
            if b < best.0 {
                best = (b, m);
            }
            Ok(())
        };
        consider(lo)?;
        consider(hi)?;
        if self.m_c2 != T::ZERO {
            consider(self.conservative_moisture)?;
            let step = (hi - lo) / T::of(32.0);
            let mut m = lo;
            for _ in 0..31 {
                m += step;
                consider(m)?;
            }
        }
        Ok(best)
    }

    /// [`PredictorOf::predict`] with its two-sided prediction bounds at
    /// `confidence`: of a new pellet's crushing load (and the disc limits
    /// at those loads) and of the Y2 a DEM run at the returned parameters
    /// gives. [`Error::NoUncertainty`] when the set carries no moisture-line
    /// interval; without a surface interval the surface bounds are NaN.
    pub fn predict_bounds(
        &self,
        moisture_pct: T,
        spreader: &SpreaderGeometry,
        confidence: Confidence,
    ) -> Result<(PredictionOf<T>, BoundsOf<T>), Error> {
        let (p, x, (r, s)) = self.predict_coded(moisture_pct, spreader)?;
        let (lo, hi) = self.load_bounds_unchecked(moisture_pct, confidence)?;
        let nan = T::of(f64::NAN);
        let (s_lo, s_hi) = match self.y2_interval.half_width(&basis4(&x), confidence) {
            Some(h) => (p.surface_load_n - h, p.surface_load_n + h),
            None => (nan, nan),
        };
        Ok((
            p,
            BoundsOf {
                confidence,
                max_load_lower_n: lo,
                max_load_upper_n: hi,
                disc_speed_limit_lower_rpm: self.disc_limit(lo, r, s),
                disc_speed_limit_upper_rpm: self.disc_limit(hi, r, s),
                surface_load_lower_n: s_lo,
                surface_load_upper_n: s_hi,
            },
        ))
    }

    fn geometry(&self, spreader: &SpreaderGeometry) -> Result<(T, T), Error> {
        let r = in_range(
            T::of32(spreader.vane_entry_radius_m),
            self.radius.0,
            self.radius.1,
            "vane entry radius",
        )?;
        let s = in_range(
            T::of32(spreader.safety_factor),
            self.safety.0,
            self.safety.1,
            "safety factor",
        )?;
        Ok((r, s))
    }

    fn disc_limit(&self, load: T, r: T, s: T) -> T {
        let v = hertz::impact_speed(self.speed_k, load);
        let rpm_per_rad_s = T::of(60.0 / (2.0 * core::f64::consts::PI));
        v / (s * r) * rpm_per_rad_s
    }

    fn finish(&self, load: T, x: &[T; N_PARAMS], r: T, s: T) -> PredictionOf<T> {
        let mut p = [T::ZERO; N_PARAMS];
        for (((p, x), c), h) in p
            .iter_mut()
            .zip(x.iter())
            .zip(self.center.iter())
            .zip(self.half.iter())
        {
            *p = *c + *x * *h;
        }
        let [a, b, d, e] = p;
        let v = hertz::impact_speed(self.speed_k, load);
        let rpm_per_rad_s = T::of(60.0 / (2.0 * core::f64::consts::PI));
        // the same operations as `disc_limit` (which bounds reuse)
        PredictionOf {
            max_load_n: load,
            a_n_per_m3: a,
            b_n_per_m3: b,
            c_pa: self.c_pa,
            d_pa: d,
            e_mm: e,
            displacement_at_peak_mm: self.y1.eval(x),
            surface_load_n: self.y2.eval(x),
            impact_speed_limit_m_per_s: v,
            disc_speed_limit_rpm: v / (s * r) * rpm_per_rad_s,
        }
    }
}

fn clamp_box<T: Real>(x: &[T; N_PARAMS]) -> [T; N_PARAMS] {
    let mut o = *x;
    for v in o.iter_mut() {
        *v = clamp(*v, -T::ONE, T::ONE);
    }
    o
}
