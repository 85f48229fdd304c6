//! The SLURM job array of a campaign: one array task per spec, each running
//! `fertibond campaign run-one` (finished runs are skipped, so a resubmitted
//! array only redoes what is missing), and the checks that make its options
//! safe to write into a script.

use super::{Campaign, CampaignError};

/// Options of the SLURM job-array script.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// Path of the `fertibond` binary on the cluster (default: `fertibond`).
    pub binary: String,
    /// Wall-time limit per array task, `HH:MM:SS` (default: `01:00:00`).
    pub time_limit: String,
    /// Most tasks running at once (`%N` of `--array`), if limited.
    pub max_parallel: Option<usize>,
    /// Partition, if any.
    pub partition: Option<String>,
}

impl Default for SlurmOptions {
    fn default() -> Self {
        Self {
            binary: "fertibond".into(),
            time_limit: "01:00:00".into(),
            max_parallel: None,
            partition: None,
        }
    }
}

impl SlurmOptions {
    /// Checks the options: `time_limit` in one of SLURM's forms (`MM`,
    /// `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`, `D-HH:MM:SS`), `max_parallel`
    /// at least 1, a non-empty `binary` without control characters (it is
    /// quoted for the shell), and a `partition` of letters, digits, `_`, `-`,
    /// `.` and `,` (an `#SBATCH` line cannot quote).
    pub fn check(&self) -> Result<(), CampaignError> {
        let bad = |option: &'static str, value: &str, why: &str| CampaignError::SlurmOption {
            option,
            value: value.to_string(),
            why: why.to_string(),
        };
        if !slurm_time_ok(&self.time_limit) {
            return Err(bad(
                "--time",
                &self.time_limit,
                "use a SLURM time: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS \
                 (digits; minutes and seconds below 60 where hours or days lead, \
                 hours below 24 after days)",
            ));
        }
        if self.max_parallel == Some(0) {
            return Err(bad(
                "--max-parallel",
                "0",
                "at least 1 task must run at once (leave it out for no limit)",
            ));
        }
        if self.binary.trim().is_empty() || self.binary.chars().any(char::is_control) {
            return Err(bad(
                "--binary",
                &self.binary,
                "must be a non-empty path without control characters",
            ));
        }
        if let Some(p) = &self.partition {
            if p.is_empty()
                || !p
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.,".contains(c))
            {
                return Err(bad(
                    "--partition",
                    p,
                    "a partition name (or a comma-separated list) of letters, digits, `_`, `-` \
                     and `.`; an #SBATCH line cannot hold spaces, quotes or `;`",
                ));
            }
        }
        Ok(())
    }
}

/// Whether `t` is one of SLURM's time forms (see [`SlurmOptions::check`]).
fn slurm_time_ok(t: &str) -> bool {
    let num = |s: &str| -> Option<u64> {
        (!s.is_empty() && s.len() <= 9 && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse().ok())
            .flatten()
    };
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => match num(d) {
            Some(_) => (true, r),
            None => return false,
        },
        None => (false, t),
    };
    let parts: Option<Vec<u64>> = rest.split(':').map(num).collect();
    let Some(parts) = parts else {
        return false;
    };
    match (days, parts.as_slice()) {
        // MM, MM:SS, HH:MM:SS
        (false, [_]) => true,
        (false, [_, s]) => *s < 60,
        (false, [_, m, s]) => *m < 60 && *s < 60,
        // D-HH, D-HH:MM, D-HH:MM:SS
        (true, [h]) => *h < 24,
        (true, [h, m]) => *h < 24 && *m < 60,
        (true, [h, m, s]) => *h < 24 && *m < 60 && *s < 60,
        _ => false,
    }
}

/// `s` as one shell word: unchanged when it holds only characters the shell
/// leaves alone, else single-quoted (`'` written as `'\''`).
fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./+:=@%,".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// [`slurm_script`] after [`SlurmOptions::check`] and a check that the
/// campaign directory can be written into the script's `#SBATCH --output`
/// line (no whitespace, quotes, backslashes or control characters).
pub fn try_slurm_script(campaign: &Campaign, opts: &SlurmOptions) -> Result<String, CampaignError> {
    opts.check()?;
    let dir = campaign.dir.display().to_string();
    if dir
        .chars()
        .any(|c| c.is_whitespace() || c.is_control() || "\"'\\".contains(c))
    {
        return Err(CampaignError::SlurmOption {
            option: "--dir",
            value: dir,
            why: "the #SBATCH --output line cannot hold whitespace, quotes or backslashes: \
                  use a campaign directory without them"
                .into(),
        });
    }
    Ok(slurm_script(campaign, opts))
}

/// A SLURM job-array script: task `i` runs the i-th spec (design order) with
/// `fertibond campaign run-one`; afterwards run `fertibond campaign collect`.
/// Finished runs are skipped, so resubmitting the array after a failure
/// only redoes what is missing. The binary and the directory are quoted for
/// the shell where needed; the options are not checked here (see
/// [`try_slurm_script`]).
pub fn slurm_script(campaign: &Campaign, opts: &SlurmOptions) -> String {
    let n = campaign.index.runs.len();
    let dir = campaign.dir.display().to_string();
    let bin = shell_word(&opts.binary);
    let qdir = shell_word(&dir);
    // The spec path: the directory's characters inside double quotes where
    // that is safe (the form written so far), else its quoted word.
    let spec_path = if qdir == dir && !dir.is_empty() {
        format!("\"{dir}/runs/$ID/spec.json\"")
    } else {
        format!("{qdir}\"/runs/$ID/spec.json\"")
    };
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!(
        "#SBATCH --job-name=fertibond-{}\n",
        campaign.index.name
    ));
    let last = n.saturating_sub(1);
    match opts.max_parallel {
        Some(p) => s.push_str(&format!("#SBATCH --array=0-{last}%{p}\n")),
        None => s.push_str(&format!("#SBATCH --array=0-{last}\n")),
    }
    s.push_str("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n");
    s.push_str(&format!("#SBATCH --time={}\n", opts.time_limit));
    if let Some(p) = &opts.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    s.push_str(&format!(
        "#SBATCH --output={dir}/slurm-%A_%a.out\n\n# {n} runs of campaign '{}' (settings hash {}).\n# After the array: {bin} campaign collect --dir {qdir}\nset -euo pipefail\nRUNS=(\n",
        campaign.index.name, campaign.index.settings_hash
    ));
    for id in &campaign.index.runs {
        s.push_str(&format!("  {id}\n"));
    }
    s.push_str(&format!(
        ")\nID=\"${{RUNS[$SLURM_ARRAY_TASK_ID]}}\"\nexec {bin} campaign run-one {spec_path}\n"
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_times_in_slurm_forms_only() {
        for ok in [
            "30",
            "0",
            "90:30",
            "01:00:00",
            "100:00:00",
            "2-0",
            "2-12",
            "1-12:30",
            "1-00:00:00",
        ] {
            assert!(slurm_time_ok(ok), "{ok}");
        }
        for bad in [
            "",
            "bogus",
            "1h",
            "1:2:3:4",
            "-1",
            "1-",
            "-",
            "1-24",
            "1-2:60",
            "1:60:00",
            "10:61",
            "1-2-3",
            " 10",
            "1e3",
            "1:",
            "+5",
            "9999999999",
        ] {
            assert!(!slurm_time_ok(bad), "{bad}");
        }
    }

    #[test]
    fn slurm_options_are_checked() {
        let ok = SlurmOptions::default();
        ok.check().unwrap();
        let with = |f: &dyn Fn(&mut SlurmOptions)| {
            let mut o = SlurmOptions::default();
            f(&mut o);
            o.check().unwrap_err().to_string()
        };
        let e = with(&|o| o.time_limit = "bogus".into());
        assert!(
            e.contains("`--time` = \"bogus\"") && e.contains("HH:MM:SS"),
            "{e}"
        );
        let e = with(&|o| o.max_parallel = Some(0));
        assert!(e.contains("`--max-parallel` = \"0\""), "{e}");
        let e = with(&|o| o.partition = Some("a b;rm -rf x".into()));
        assert!(
            e.contains("`--partition`") && e.contains("a b;rm -rf x"),
            "{e}"
        );
        let e = with(&|o| o.binary = "fert\nbond".into());
        assert!(e.contains("`--binary`"), "{e}");
        let mut o = SlurmOptions {
            partition: Some("gpu,long-1.a_b".into()),
            max_parallel: Some(4),
            ..SlurmOptions::default()
        };
        o.check().unwrap();
        o.binary = "/opt/my bin/fertibond".into();
        o.check().unwrap();
    }

    #[test]
    fn shell_words_are_quoted_only_where_needed() {
        assert_eq!(shell_word("fertibond"), "fertibond");
        assert_eq!(
            shell_word("/opt/fb-1.0/bin/fertibond"),
            "/opt/fb-1.0/bin/fertibond"
        );
        assert_eq!(shell_word("my bin"), "'my bin'");
        assert_eq!(shell_word("it's"), "'it'\\''s'");
        assert_eq!(shell_word("$(rm -rf x)"), "'$(rm -rf x)'");
        assert_eq!(shell_word(""), "''");
    }
}
