//! The machinery every stage of a regeneration shares: [`RunBuilder`] turns
//! five factor values into a compression run at the regeneration's
//! resolution and material; [`Ctx`] runs a stage's runs as a resumable
//! campaign under `DIR/campaigns/STAGE/`, times the stages and collects
//! failed runs and runs that did not reach their peak; and the functions that
//! turn a stage's records into table rows and fits.

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use super::error::{fit_err, io_err, RegenError};
use super::options::{RegenOptions, Resolution};
use super::result::{Factor5, RunRow, StageTime, FACTORS};
use super::sources::Sources;
use crate::campaign::{self, FactorValue, RunRecord, RunSpec, RunStatus};
use crate::dem::CompressionConfig;
use crate::fit::{FitSettings, FittedModel, ModelKind, RunData};
use crate::measured::{ContactChoice, MaterialFile};

/// A stage's runs with their records, in design order.
pub(crate) type Records = Vec<(RunSpec, RunRecord)>;

/// Builds the runs of a regeneration: the paper's compression test at the
/// resolution, pellet density and contact coefficients of the regeneration.
pub(crate) struct RunBuilder {
    /// The resolution.
    pub res: Resolution,
    /// The pellet material.
    pub material: MaterialFile,
    /// The contact coefficients.
    pub choice: ContactChoice,
}

impl RunBuilder {
    /// The compression test with bonding factors `f` on packing `seed`.
    fn config(&self, f: &Factor5, seed: u64) -> CompressionConfig {
        let r = &self.res;
        let mut c = CompressionConfig::paper(f[0], f[1], f[2], f[3], f[4]);
        c.pellet.sphere_radius_mm = r.sphere_radius_mm;
        c.pellet.length_mm = r.length_mm;
        c.pellet.seed = seed;
        c.pellet.density_kg_per_m3 = self.material.pellet.density_kg_per_m3;
        c.contact.pellet = self.material.dem_material();
        c.contact.pellet_pellet = self.choice.pellet_pellet;
        c.contact.pellet_plate = self.choice.pellet_plate;
        c.loading.plate_speed_mm_per_s = r.plate_speed_mm_per_s;
        c.loading.max_travel_mm = r.max_travel_mm;
        c.loading.output_every_mm = r.output_every_mm;
        c.time.timestep_fraction = r.timestep_fraction;
        if r.edem_rules {
            c.apply_edem_rules();
        }
        c
    }

    /// The run `id` with factors `f` (coded values `coded`, if a design's).
    pub fn spec(&self, id: String, f: &Factor5, coded: Option<&[f64]>, seed: u64) -> RunSpec {
        RunSpec {
            id,
            factors: FACTORS
                .iter()
                .enumerate()
                .map(|(i, n)| FactorValue {
                    name: (*n).to_string(),
                    coded: coded.and_then(|c| c.get(i).copied()),
                    actual: f[i],
                })
                .collect(),
            config: self.config(f, seed),
        }
    }
}

/// The settings hashed into every campaign of a regeneration: a campaign
/// planned with other settings is refused unless `--force`.
#[derive(Serialize)]
pub(crate) struct StageSettings<'a> {
    /// The campaign's stage name.
    pub stage: &'a str,
    /// The resolution.
    pub resolution: &'a Resolution,
    /// The design pellet's packing seed.
    pub seed: u64,
    /// The pellet material.
    pub material: &'a MaterialFile,
}

/// The state a regeneration threads through its stages.
pub(crate) struct Ctx<'a> {
    /// The options.
    pub opts: &'a RegenOptions,
    /// The run builder.
    pub b: RunBuilder,
    /// Stage times so far.
    pub times: Vec<StageTime>,
    /// Failed runs so far: (run id, error).
    pub failed: Vec<(String, String)>,
    /// Runs that did not reach their peak: (campaign, run id, largest load N).
    pub not_peaked: Vec<(String, String, f64)>,
}

impl<'a> Ctx<'a> {
    /// A context for `opts` and its sources; creates the output directory.
    pub fn new(opts: &'a RegenOptions, sources: &Sources) -> Result<Self, RegenError> {
        std::fs::create_dir_all(&opts.out).map_err(io_err(&opts.out))?;
        Ok(Ctx {
            opts,
            b: RunBuilder {
                res: opts.resolution.clone(),
                material: sources.material.clone(),
                choice: sources.choice,
            },
            times: Vec::new(),
            failed: Vec::new(),
            not_peaked: Vec::new(),
        })
    }

    /// [`RunBuilder::spec`].
    pub fn spec(&self, id: String, f: &Factor5, coded: Option<&[f64]>, seed: u64) -> RunSpec {
        self.b.spec(id, f, coded, seed)
    }

    /// A progress line on stderr, unless `--quiet`.
    pub fn say(&self, msg: &str) {
        if !self.opts.quiet {
            eprintln!("{msg}");
        }
    }

    /// Creates the output subdirectory `name`.
    pub fn output_dir(&self, name: &str) -> Result<PathBuf, RegenError> {
        let dir = self.opts.out.join(name);
        std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        Ok(dir)
    }

    /// Runs the campaign `name` of `specs` (resuming it; with
    /// `--plan-only`, plans it and stops with [`RegenError::Planned`] while
    /// runs are missing) and returns every run's record.
    pub fn stage(&mut self, name: &str, specs: Vec<RunSpec>) -> Result<Records, RegenError> {
        let t0 = Instant::now();
        let dir = self.opts.out.join("campaigns").join(name);
        let settings = StageSettings {
            stage: name,
            resolution: &self.b.res,
            seed: self.opts.seed,
            material: &self.b.material,
        };
        let c = campaign::plan_with(&dir, name, &settings, &specs, self.opts.force)?;
        let pending = c.pending()?.len();
        if self.opts.plan_only && pending > 0 {
            campaign::collect(&c)?;
            std::fs::write(
                dir.join("slurm.sh"),
                campaign::slurm_script(&c, &campaign::SlurmOptions::default()),
            )
            .map_err(io_err(&dir))?;
            return Err(RegenError::Planned {
                stage: name.to_string(),
                dir,
                pending,
            });
        }
        let now = c.run_pending(self.opts.threads, self.opts.quiet)?;
        campaign::collect(&c)?;
        let recs = c.complete_records()?;
        self.note_records(name, &recs);
        let secs = t0.elapsed().as_secs_f64();
        self.say(&format!(
            "stage {name}: {} runs ({now} run now) in {secs:.1} s",
            recs.len()
        ));
        self.times.push(StageTime {
            stage: name.into(),
            seconds: secs,
            runs: recs.len(),
            runs_now: now,
            run_seconds_sum: recs.iter().map(|(_, r)| r.wall_time_s).sum(),
        });
        Ok(recs)
    }

    /// Lists the failed runs of campaign `name` and those whose load did not
    /// fall past its peak before the travel cap.
    fn note_records(&mut self, name: &str, recs: &Records) {
        for (_, r) in recs {
            if r.status == RunStatus::Failed {
                let e = r.error.clone().unwrap_or_default();
                self.say(&format!("  run {} FAILED: {e}", r.id));
                self.failed.push((r.id.clone(), e));
            } else if r.peak_reached == Some(false) {
                let y = r.peak_load_n.unwrap_or(f64::NAN);
                self.say(&format!(
                    "  run {}: PEAK NOT REACHED at the {} mm travel cap (largest load {y:.2} N)",
                    r.id, self.b.res.max_travel_mm
                ));
                self.not_peaked.push((name.to_string(), r.id.clone(), y));
            }
        }
    }

    /// Runs `f` as the stage `name` without simulations (a fit), timed.
    pub fn timed<T>(
        &mut self,
        name: &str,
        f: impl FnOnce(&mut Self) -> Result<T, RegenError>,
    ) -> Result<T, RegenError> {
        let t0 = Instant::now();
        let v = f(self)?;
        let secs = t0.elapsed().as_secs_f64();
        self.say(&format!("stage {name}: {secs:.2} s"));
        self.times.push(StageTime::without_runs(name, secs));
        Ok(v)
    }
}

/// A run's A..E.
pub(crate) fn factors_of(s: &RunSpec) -> Factor5 {
    let b = &s.config.bond;
    [
        b.normal_stiffness_n_per_m3,
        b.shear_stiffness_n_per_m3,
        b.critical_normal_stress_pa,
        b.critical_shear_stress_pa,
        b.bond_radius_mm,
    ]
}

/// A stage's records as table rows.
pub(crate) fn rows(recs: &[(RunSpec, RunRecord)]) -> Vec<RunRow> {
    recs.iter()
        .map(|(s, r)| RunRow {
            id: s.id.clone(),
            factors: factors_of(s),
            seed: s.config.pellet.seed,
            y1_mm: r.y1(),
            y2_n: r.y2(),
            error: r.error.clone(),
            peak_reached: r.peak_reached,
        })
        .collect()
}

/// Refuses a stage with fewer than `min_ok` runs that gave a load.
pub(crate) fn require_ok(
    stage: &'static str,
    recs: &[(RunSpec, RunRecord)],
    min_ok: usize,
) -> Result<(), RegenError> {
    let ok = recs.iter().filter(|(_, r)| r.y2().is_some()).count();
    if ok < min_ok {
        let failed = recs
            .iter()
            .filter(|(_, r)| r.y2().is_none())
            .map(|(_, r)| format!("{} ({})", r.id, r.error.as_deref().unwrap_or("?")))
            .collect::<Vec<_>>()
            .join("; ");
        return Err(RegenError::TooManyFailures {
            stage,
            ok,
            total: recs.len(),
            failed,
        });
    }
    Ok(())
}

/// Which response of a run a fit takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Response {
    /// Y1, the travel at peak (mm).
    Y1,
    /// Y2, the peak load (N).
    Y2,
}

/// Fits `kind` to the successful runs of `recs`: factors `idx` (indices
/// into [`FACTORS`]) named `names`, response `resp`.
pub(crate) fn fit_runs(
    what: &str,
    names: &[&str],
    idx: &[usize],
    recs: &[(RunSpec, RunRecord)],
    resp: Response,
    kind: ModelKind,
) -> Result<(FitSettings, RunData, FittedModel), RegenError> {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (s, r) in recs {
        let v = match resp {
            Response::Y1 => r.y1(),
            Response::Y2 => r.y2(),
        };
        if let Some(v) = v {
            let f = factors_of(s);
            x.push(idx.iter().map(|&i| f[i]).collect());
            y.push(v);
        }
    }
    let name = match resp {
        Response::Y1 => "Y1",
        Response::Y2 => "Y2",
    };
    let data = RunData::from_rows(names, name, x, y).map_err(fit_err(what))?;
    let settings = FitSettings::new(kind);
    let model = settings.fit(&data).map_err(fit_err(what))?;
    Ok((settings, data, model))
}
