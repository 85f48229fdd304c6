//! `DIR/report.md`: the regeneration's numbers, section by section, beside
//! the paper's ([`PaperTables`]), with links to the figures that
//! [`super::svg`] writes.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::regen::options::ASCENT_BATCH;
use crate::regen::paper::{PaperTables, PAPER_MEAN_ERROR_PCT, PAPER_SIGNIFICANT_Y2};
use crate::regen::result::{Regeneration, FACTORS};

/// The whole report; `residual_figures` are the residual diagnostics of the
/// reduced Box-Behnken model, as written.
pub(crate) fn render(
    g: &Regeneration,
    paper: &PaperTables,
    residual_figures: &[PathBuf],
) -> String {
    let mut md = String::new();
    header(&mut md, g);
    runs_overview(&mut md, g);
    screening(&mut md, g, paper);
    ascent(&mut md, g, paper);
    box_behnken(&mut md, g, paper, residual_figures);
    moisture(&mut md, g);
    validation(&mut md, g, paper);
    intervals(&mut md, g);
    closing(&mut md, g);
    md
}

/// A coefficient's sign.
fn sign(v: f64) -> &'static str {
    if v > 0.0 {
        "+"
    } else if v < 0.0 {
        "-"
    } else {
        "0"
    }
}

/// `v` to `prec` decimals, `-` if absent.
fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("-".into(), |v| format!("{v:.prec$}"))
}

/// A load with `>=` when the run's peak was not reached at the travel cap.
fn capped(v: Option<f64>, peak_reached: Option<bool>) -> String {
    match (v, peak_reached) {
        (Some(v), Some(false)) => format!(">={v:.2}"),
        (v, _) => opt(v, 2),
    }
}

/// A p value as Design-Expert prints it.
fn fmt_p(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 1e-4 => "<0.0001".into(),
        Some(p) => format!("{p:.4}"),
        None => "-".into(),
    }
}

/// Title, resolution, inputs and contact coefficients.
fn header(md: &mut String, g: &Regeneration) {
    let res = &g.resolution;
    let _ = writeln!(md, "# fertibond regeneration report\n");
    let _ = writeln!(
        md,
        "Resolution `{}`: sphere radius {} mm, pellet {} mm long, plate {} mm/s, travel <= {} mm, \
         time step {} of critical, {} validation replicates; packing seed {}. Measured data: `{}`. \
         Material: `{}`.\n",
        res.name,
        res.sphere_radius_mm,
        res.length_mm,
        res.plate_speed_mm_per_s,
        res.max_travel_mm,
        res.timestep_fraction,
        res.replicates,
        g.seed,
        g.measured_file,
        g.material_file
    );
    if res.edem_rules {
        let _ = writeln!(
            md,
            "Construction: the EDEM-equivalent pellet (`--edem`): EDEM's separation rule, the plate \
             starting {} mm clear (Y1 counts from there; the travel cap grows by the gap).\n",
            crate::dem::EDEM_PLATE_GAP_MM
        );
    }
    let c = &g.contact;
    let _ = writeln!(
        md,
        "Contact coefficients (midpoints of the Table 2 range intersections): pellet-pellet e = {:.4}, \
         mu = {:.4}, mu_r = {:.4}; pellet-steel e = {:.4}, mu = {:.4}, mu_r = {:.4}.\n",
        c.pellet_pellet.restitution,
        c.pellet_pellet.friction,
        c.pellet_pellet.rolling_friction,
        c.pellet_plate.restitution,
        c.pellet_plate.friction,
        c.pellet_plate.rolling_friction
    );
}

/// Stage times, failed runs and runs that did not reach their peak.
fn runs_overview(md: &mut String, g: &Regeneration) {
    let res = &g.resolution;
    // Stage times.
    let _ = writeln!(
        md,
        "## Stage times\n\nWall clock of this invocation (a resumed stage costs ~0 s) and the sum of the runs' own wall times (the stage's cost on one core, kept across resumes).\n\n| stage | runs (run now) | wall s | sum of run s |\n|---|---|---|---|"
    );
    for t in &g.stage_times {
        let _ = writeln!(
            md,
            "| {} | {} ({}) | {:.1} | {:.1} |",
            t.stage, t.runs, t.runs_now, t.seconds, t.run_seconds_sum
        );
    }
    if g.failed_runs.is_empty() {
        let _ = writeln!(md, "\nNo run failed.\n");
    } else {
        let _ = writeln!(
            md,
            "\n**Failed runs** (excluded from the fits, listed in each campaign's results.csv):\n"
        );
        for (id, e) in &g.failed_runs {
            let _ = writeln!(md, "- `{id}`: {e}");
        }
        md.push('\n');
    }
    if g.peak_not_reached.is_empty() {
        let _ = writeln!(
            md,
            "Every successful run's load fell past its peak before the {} mm travel cap.\n",
            res.max_travel_mm
        );
    } else {
        let _ = writeln!(
            md,
            "**Peak not reached** (the {} mm travel cap ended the run before the load fell past its peak; \
             the Y2 used is the largest load up to the cap, a lower bound of the peak, marked `>=` in the tables below):\n",
            res.max_travel_mm
        );
        for (stage, id, y) in &g.peak_not_reached {
            let _ = writeln!(md, "- `{stage}/{id}`: {y:.2} N at the cap");
        }
        md.push('\n');
    }
}

/// Section 1: screening against Tables 4 and 5.
fn screening(md: &mut String, g: &Regeneration, paper: &PaperTables) {
    let _ = writeln!(
        md,
        "## 1. Plackett-Burman screening (paper Tables 4 and 5)\n\n\
         Y2 first-order model, coded coefficients (N per coded unit) and p values, alpha = {}. \
         Paper columns: its Table 4 refitted by our fit engine (coefficient) and its Table 5 as printed (p).\n\n\
         | factor | ours: coef | ours: p | ours: significant | paper: coef | paper: p (Table 5) | paper: significant | sign agrees |\n|---|---|---|---|---|---|---|---|",
        g.screening.alpha
    );
    let mut sig_ours = Vec::new();
    let mut sign_agree = 0;
    for (i, f) in g.screening.factors.iter().enumerate() {
        let pc = paper.screening_y2_coded.map(|c| c[i]);
        let pp = paper.screening_y2_p.get(i).cloned().flatten();
        let paper_sig = PAPER_SIGNIFICANT_Y2.contains(&f.name.as_str());
        let agree = pc.map(|pc| sign(pc) == sign(f.y2_coefficient));
        if agree == Some(true) {
            sign_agree += 1;
        }
        if f.significant {
            sig_ours.push(f.name.clone());
        }
        let _ = writeln!(
            md,
            "| {} | {:.3} | {} | {} | {} | {} | {} | {} |",
            f.name,
            f.y2_coefficient,
            fmt_p(f.y2_p),
            if f.significant { "yes" } else { "no" },
            opt(pc, 3),
            pp.unwrap_or_else(|| "-".into()),
            if paper_sig { "yes" } else { "no" },
            match agree {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "-",
            }
        );
    }
    let _ = writeln!(
        md,
        "\nScreening R² (Y2) = {:.4}; Y1 coefficients: {}.\n",
        g.screening.y2.r2,
        g.screening
            .factors
            .iter()
            .map(|f| format!(
                "{} {:+.4} mm (p {})",
                f.name,
                f.y1_coefficient,
                fmt_p(f.y1_p)
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let paper_set: Vec<String> = PAPER_SIGNIFICANT_Y2.iter().map(|s| s.to_string()).collect();
    let _ = writeln!(
        md,
        "**Significant factors for Y2**: ours {{{}}}, paper {{{}}}: {}. Effect signs agree for {sign_agree} of 5 factors.\n",
        sig_ours.join(", "),
        paper_set.join(", "),
        if sig_ours == paper_set { "**match**" } else { "**differ**" }
    );
    let _ = writeln!(md, "Runs (Y1 mm, Y2 N; `>=`: peak not reached at the travel cap):\n\n| run | A | B | C | D | E | Y1 | Y2 |\n|---|---|---|---|---|---|---|---|");
    for r in &g.screening.runs {
        let f = r.factors;
        let _ = writeln!(
            md,
            "| {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3} | {} | {} |",
            r.id,
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            opt(r.y1_mm, 3),
            capped(r.y2_n, r.peak_reached)
        );
    }
    let _ = writeln!(md, "\n![Pareto chart](fig_pareto_screening_y2.svg)\n");
}

/// Section 2: steepest ascent against Table 6.
fn ascent(md: &mut String, g: &Regeneration, paper: &PaperTables) {
    let a = &g.ascent;
    let _ = writeln!(
        md,
        "## 2. Steepest {} (paper Table 6)\n\n\
         Target {:.2} N (the measured mean at {} %); simulated centre {:.2} N. Step rule: along the first-order gradient of the \
         significant factors, the base factor's coded step s = |target - centre| / (n G) with n = {} and \
         G = |b|²/|b_max| = {:.2} N per coded unit, so that the screening model (shifted through the simulated centre) \
         reaches the target at step {}: s = {:.4}{}. Steps lie at t = 1, 2, ..., n base steps from the centre, then at doubling distances; \
         they are simulated {} at a time until one passes the target (a wide bracket is then refined at its thirds), \
         and the simulated step nearest the target is kept. \
         Coded step per factor (one base step): {}. {}\n\n\
         | step | t | A | B | C | D | E | predicted Y2 | simulated Y2 | Y1 |\n|---|---|---|---|---|---|---|---|---|---|",
        if a.ascent { "ascent" } else { "descent" },
        a.target_n,
        a.target_moisture_pct,
        a.centre_y2_n,
        a.target_steps,
        a.gain_n_per_unit,
        a.target_steps,
        a.base_step_coded,
        if a.capped { " (capped)" } else { "" },
        ASCENT_BATCH,
        FACTORS
            .iter()
            .zip(a.step_coded)
            .map(|(n, s)| format!("{n} {s:+.4}"))
            .collect::<Vec<_>>()
            .join(", "),
        a.truncated.clone().unwrap_or_default()
    );
    for s in &a.steps {
        let f = s.actual;
        let _ = writeln!(
            md,
            "| {}{} | {} | {:.4e} | {:.4e} | {:.3e} | {:.4e} | {:.5} | {:.2} | {} | {} |",
            s.k,
            if s.k == a.chosen { " (chosen)" } else { "" },
            s.t,
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            s.predicted_y2_n,
            capped(s.y2_n, s.peak_reached),
            opt(s.y1_mm, 3)
        );
    }
    let landed = a
        .steps
        .get(a.chosen)
        .map(|s| s.actual)
        .unwrap_or([f64::NAN; 5]);
    let _ = writeln!(
        md,
        "\n**Where it lands**: ours A = {:.3e}, B = {:.3e}, C = {:.3e}, D = {:.3e}, E = {:.4}; \
         the paper's step 3: A = 3.36e10, B = 2.24e10, D = 3.6e6, E = 0.30 (79.40 N), C at 2.0e7.\n",
        landed[0], landed[1], landed[2], landed[3], landed[4]
    );
    if let Some(t6) = &paper.ascent {
        let h = &t6.header;
        let _ = writeln!(
            md,
            "Paper Table 6 as printed:\n\n| {} |\n|{}",
            h.join(" | "),
            "---|".repeat(h.len())
        );
        for r in &t6.rows {
            let _ = writeln!(md, "| {} |", r.join(" | "));
        }
        md.push('\n');
    }
}

/// Section 3: Box-Behnken against Tables 7 and 8.
fn box_behnken(
    md: &mut String,
    g: &Regeneration,
    paper: &PaperTables,
    residual_figures: &[PathBuf],
) {
    let b = &g.bbd;
    let pbbd = paper.bbd_y2_full.as_ref();
    let _ = writeln!(
        md,
        "## 3. Box-Behnken (paper Tables 7 and 8)\n\nCentre A = {:.3e}, B = {:.3e}, D = {:.3e}, E = {:.4}; half ranges {:.3e}, {:.3e}, {:.3e}, {:.4}; C = {:.3e} Pa.\n\n\
         | statistic (Y2) | ours: full | ours: reduced | paper (Table 7 refitted, full) |\n|---|---|---|---|\n\
         | R² | {:.4} | {:.4} | {} |\n| adj R² | {:.4} | {:.4} | {} |\n| pred R² | {} | {} | {} |\n| std dev (N) | {:.3} | {:.3} | {} |\n| terms | {} | {} | {} |\n",
        b.centre[0], b.centre[1], b.centre[2], b.centre[3],
        b.half_range[0], b.half_range[1], b.half_range[2], b.half_range[3],
        b.c_pa,
        b.y2_full.r2, b.y2_reduced.r2, opt(pbbd.map(|p| p.stats.r2), 4),
        b.y2_full.adj_r2, b.y2_reduced.adj_r2, opt(pbbd.map(|p| p.stats.adj_r2), 4),
        opt(b.y2_full.pred_r2, 4), opt(b.y2_reduced.pred_r2, 4), opt(pbbd.and_then(|p| p.stats.pred_r2), 4),
        b.y2_full.std_dev, b.y2_reduced.std_dev, opt(pbbd.map(|p| p.stats.std_dev), 3),
        b.y2_full.terms.len(), b.y2_reduced.terms.len(), pbbd.map_or(0, |p| p.coefficients.len()),
    );
    let _ = writeln!(
        md,
        "Reduced model terms: {}. Dropped (p at removal): {}.\n",
        b.y2_reduced.terms.join(", "),
        b.y2_reduced
            .removed
            .iter()
            .map(|r| format!("{} ({:.3})", r.term, r.p))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(md, "Full-model ANOVA for Y2, ours vs the paper's Table 7 refitted:\n\n| source | ours: F | ours: p | paper: F | paper: p |\n|---|---|---|---|---|");
    for row in &b.y2_full.anova {
        let pr = pbbd.and_then(|p| p.anova_row(&row.term));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            row.term,
            opt(row.f, 2),
            fmt_p(row.p),
            opt(pr.and_then(|r| r.f), 2),
            fmt_p(pr.and_then(|r| r.p))
        );
    }
    md.push_str("\nResidual diagnostics of the reduced model:\n\n");
    for p in residual_figures {
        if let Some(n) = p.file_name() {
            let _ = writeln!(md, "![{0}]({0})", n.to_string_lossy());
        }
    }
    md.push('\n');
}

/// Section 4: the moisture line against Eq. 12.
fn moisture(md: &mut String, g: &Regeneration) {
    let (c0, c1) = g.moisture_line;
    let _ = writeln!(
        md,
        "## 4. Moisture model (paper Eq. 12, Fig. 10)\n\nOurs: Y = {c1:.4} M + {c0:.3} (R² = {:.4}, {} samples); paper: Y = -2.9 M + 116.193.\n\n![max load vs moisture](fig_moisture.svg)\n",
        g.moisture_model.r2, g.moisture_model.runs
    );
}

/// Sections 5-6: parameters per moisture and validation against Table 9
/// and Fig. 11.
fn validation(md: &mut String, g: &Regeneration, paper: &PaperTables) {
    let _ = writeln!(
        md,
        "## 5-6. Parameters per moisture and validation (paper Table 9, Fig. 11)\n\n\
         U = t(0.975, n-1) sqrt(s²/n + MSE_BBD) is the run's stated 95 % uncertainty of the simulated mean.\n\n\
         | moisture % | measured N | target N | A | B | D | E | surface N | simulated N (replicates) | mean N | rel. error % | U N | within U | paper A | paper B | paper D | paper E |\n|{}",
        "---|".repeat(17)
    );
    for v in &g.validation {
        let paper = paper.parameters_at(v.moisture_content_pct);
        let p = v.params;
        let pp = paper.unwrap_or_else(|| ["-".into(), "-".into(), "-".into(), "-".into()]);
        let _ = writeln!(
            md,
            "| {} | {:.2} | {:.2}{} | {:.3e} | {:.3e} | {:.3e} | {:.4} | {:.2} | {} | {:.2} | {:.2} | {} | {} | {} | {} | {} | {} |",
            v.moisture_content_pct,
            v.measured_n,
            v.target_n,
            if v.clamped { " (clamped)" } else { "" },
            p[0], p[1], p[2], p[3],
            v.surface_n,
            v.simulated_n.iter().map(|s| opt(*s, 2)).collect::<Vec<_>>().join(", "),
            v.simulated_mean_n,
            100.0 * v.relative_error,
            opt(v.stated_u95_n, 2),
            match v.within_u95 { Some(true) => "yes", Some(false) => "**no**", None => "-" },
            pp[0], pp[1], pp[2], pp[3]
        );
    }
    let _ = writeln!(
        md,
        "\n**Mean relative error**: ours {:.2} %, paper {PAPER_MEAN_ERROR_PCT} % (Fig. 11).\n\n![validation](fig_validation.svg)\n",
        100.0 * g.mean_relative_error
    );
}

/// The bootstrap intervals of the parameters and of the moisture line.
fn intervals(md: &mut String, g: &Regeneration) {
    let Some(b) = &g.parameter_intervals else {
        let _ = writeln!(
            md,
            "## 7. Uncertainty of the parameters\n\nNo bootstrap: the predictor refused the set, so there is no inverse rule to resample.\n"
        );
        return;
    };
    let _ = writeln!(
        md,
        "## 7. Uncertainty of the parameters (bootstrap)\n\n\
         {:.0} % intervals from {} resamples of the runs already made, **{} extra DEM runs**: \
         packing shifts drawn from {} centre-point and {} validation-replicate deviations, \
         residuals of the Box-Behnken quadratic, and residuals of the {} measured samples \
         about the moisture line; the inverse rule redone on each ({} resamples refused by it). \
         Percentile intervals; method in the docs of `fertibond::regen::bootstrap`.\n\n\
         | moisture (%) | A (N/m³) | B (N/m³) | D (Pa) | E (mm) | clamped |\n|---|---|---|---|---|---|",
        100.0 * b.level,
        b.resamples,
        b.extra_dem_runs,
        b.centre_point_deviations,
        b.validation_replicate_deviations,
        b.measured_samples,
        b.refused
    );
    for r in &b.per_moisture {
        let cell = |i: usize, prec: usize| {
            let v = &r.params[i];
            format!(
                "{:.*e} [{:.*e}, {:.*e}]",
                prec, v.estimate, prec, v.lower, prec, v.upper
            )
        };
        let _ = writeln!(
            md,
            "| {:.2} | {} | {} | {} | {} | {} |",
            r.moisture_content_pct,
            cell(0, 3),
            cell(1, 3),
            cell(2, 3),
            cell(3, 3),
            r.clamped
        );
    }
    let (c0, c1) = (&b.moisture_intercept_n, &b.moisture_slope_n_per_pct);
    let _ = writeln!(
        md,
        "\nMoisture law Y = c1 M + c0: c1 = {:.4} [{:.4}, {:.4}] N per %, c0 = {:.3} [{:.3}, {:.3}] N.\n\n![parameter intervals](fig_parameter_intervals.svg)\n",
        c1.estimate, c1.lower, c1.upper, c0.estimate, c0.lower, c0.upper
    );
}

/// The curves figure, the coefficient set and where every number is.
fn closing(md: &mut String, g: &Regeneration) {
    let _ = writeln!(md, "## Force-displacement curves\n\nThe chosen steepest-ascent step and the first validation replicate of each moisture.\n\n![curves](fig_curves.svg)\n");

    let _ = writeln!(
        md,
        "## Coefficient set\n\nParameters per moisture solved by the {}.\n",
        g.inverse_rule
    );
    if let Some(r) = &g.predictor_refusal {
        let _ = writeln!(md, "**The predictor refuses these surfaces** ({r}), so the set below is written for inspection only (no blob) and cannot become a built-in set as it stands.\n");
    }
    let _ = writeln!(
        md,
        "The regenerated set (`regenerated`), for the predictor's second built-in set:\n"
    );
    for f in &g.coefficient_files {
        let _ = writeln!(md, "- `{f}`");
    }
    let _ = writeln!(md, "\nEvery number above is in `regeneration.json`; every run's spec, result and curve under `campaigns/`.");
}
