//! [`regenerate`]: the eight stages of the chain in order (see the module
//! docs of [`crate::regen`]), then the report and `regeneration.json`.

use std::time::Instant;

use super::context::Ctx;
use super::error::RegenError;
use super::options::RegenOptions;
use super::paper::PaperTables;
use super::report;
use super::result::{Models, Regeneration, StageTime};
use super::sources::Sources;
use super::{ascent, bootstrap, box_behnken, export, inverse, moisture, screening, validation};
use crate::fit::FitReport;

/// Runs the whole chain and writes `DIR/regeneration.json`, `DIR/report.md`,
/// the figures and the coefficient files.
pub fn regenerate(opts: &RegenOptions) -> Result<Regeneration, RegenError> {
    opts.check()?;
    let t_all = Instant::now();
    let sources = Sources::load(opts)?;
    let mut ctx = Ctx::new(opts, &sources)?;

    let screening = screening::run(&mut ctx, &sources.levels)?;
    let ascent = ascent::run(&mut ctx, &sources, &screening)?;
    let bbd = box_behnken::run(&mut ctx, &sources.levels, &ascent)?;
    let model_dir = ctx.output_dir("model")?;
    let moisture = moisture::run(&mut ctx, &sources.measured)?;
    let inverse = inverse::run(&mut ctx, &sources, &model_dir, &bbd, &moisture)?;
    let validation = validation::run(
        &mut ctx,
        &sources.moisture_levels,
        &bbd,
        &moisture,
        &inverse,
    )?;
    let intervals = bootstrap::run(
        &mut ctx,
        &sources.measured,
        &sources.moisture_levels,
        &bbd,
        &inverse,
        &validation.rows,
        moisture.line,
    )?;
    let coefficient_files = export::run(
        &mut ctx,
        &inverse.set,
        inverse.refusal.is_some(),
        intervals.as_ref(),
    )?;

    let regen = Regeneration {
        resolution: opts.resolution.clone(),
        seed: opts.seed,
        measured_file: sources.measured_path.display().to_string(),
        material_file: sources.material_file,
        material: sources.material,
        contact: sources.choice,
        screening: screening.summary,
        ascent,
        bbd: bbd.summary,
        moisture_model: FitReport::new(&moisture.model, &[]),
        moisture_line: moisture.line,
        validation: validation.rows,
        mean_relative_error: validation.mean_relative_error,
        parameter_intervals: intervals,
        inverse_rule: inverse.rule,
        predictor_refusal: inverse.refusal,
        coefficient_files,
        stage_times: ctx.times,
        failed_runs: ctx.failed,
        peak_not_reached: ctx.not_peaked,
    };
    let models = Models {
        pb_y2: screening.y2_model,
        bbd_y2_reduced: bbd.y2_reduced,
    };
    write_outputs(opts, regen, &models, t_all)
}

/// Writes the report (stage `report`), adds the total, and writes
/// `regeneration.json`.
fn write_outputs(
    opts: &RegenOptions,
    mut regen: Regeneration,
    models: &Models,
    t_all: Instant,
) -> Result<Regeneration, RegenError> {
    let t0 = Instant::now();
    let paper = PaperTables::read(&opts.data_dir);
    report::write(&opts.out, &regen, models, &paper)?;
    let secs = t0.elapsed().as_secs_f64();
    regen
        .stage_times
        .push(StageTime::without_runs("report", secs));
    let total = StageTime::total(&regen.stage_times, t_all.elapsed().as_secs_f64());
    regen.stage_times.push(total);
    if !opts.quiet {
        eprintln!("stage report: {secs:.2} s");
        eprintln!("total: {:.1} s", t_all.elapsed().as_secs_f64());
    }
    report::json::write(&opts.out, &regen)?;
    Ok(regen)
}
