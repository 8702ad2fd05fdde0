//! Shards of a campaign for a batch scheduler: `i/n` (1-based) takes runs
//! `[(i-1) N / n, i N / n)`; `auto` reads the index and count from the scheduler's environment
//! (a Slurm job array or a Kubernetes Indexed Job); and the check, for every merge (dispersion
//! and reliability), that the parts cover the runs exactly once.

use super::AnalysisError;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// One shard of a campaign: `index` of `count`, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
    /// First run of the shard.
    pub first_run: u64,
    /// One past the last run.
    pub end_run: u64,
}

impl Shard {
    /// Parse `i/n` (1 <= i <= n) and place it in a campaign of `runs` runs.
    pub fn parse(text: &str, runs: u64) -> Result<Self, AnalysisError> {
        let bad = |why: &str| {
            AnalysisError::input(format!(
                "--shard '{text}': {why} (expected i/n with 1 <= i <= n, e.g. 1/4)"
            ))
        };
        let (i, n) = text.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let i: u64 = i
            .trim()
            .parse()
            .map_err(|_| bad("i is not a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| bad("n is not a whole number"))?;
        if n == 0 || i == 0 || i > n {
            return Err(bad(if i == 0 {
                "shards count from 1"
            } else {
                "i must lie within 1..n"
            }));
        }
        let at = |k: u64| (u128::from(k) * u128::from(runs) / u128::from(n)) as u64;
        Ok(Self {
            index: i,
            count: n,
            first_run: at(i - 1),
            end_run: at(i),
        })
    }

    /// `--shard auto`: the index and count a batch scheduler sets, from `env`:
    /// Slurm job arrays (`SLURM_ARRAY_TASK_ID`, with `SLURM_ARRAY_TASK_COUNT`, or
    /// `SLURM_ARRAY_TASK_MIN`/`MAX`; the index counts from the array's first task) or
    /// Kubernetes Indexed Jobs (`JOB_COMPLETION_INDEX`, 0-based, with `count`, the Job's
    /// `completions`). `count`, when given, must agree with Slurm's.
    pub fn auto(
        env: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
        runs: u64,
    ) -> Result<Self, AnalysisError> {
        let num = |name: &str| -> Result<Option<u64>, AnalysisError> {
            env(name)
                .map(|v| {
                    v.trim().parse::<u64>().map_err(|_| {
                        AnalysisError::input(format!(
                            "--shard auto: {name}={v:?} is not a whole number"
                        ))
                    })
                })
                .transpose()
        };
        let (index, n) = if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let slurm_count = match (num("SLURM_ARRAY_TASK_COUNT")?, num("SLURM_ARRAY_TASK_MAX")?) {
                (Some(c), _) => Some(c),
                (None, Some(max)) if max >= min => Some(max - min + 1),
                _ => None,
            };
            let n = match (slurm_count, count) {
                (Some(a), Some(b)) if a != b => {
                    return Err(AnalysisError::input(format!(
                        "--shard auto: the Slurm array has {a} tasks but --shard-count is {b}"
                    )))
                }
                (Some(a), _) | (None, Some(a)) => a,
                (None, None) => {
                    return Err(AnalysisError::input(
                        "--shard auto: SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX (give --shard-count)",
                    ))
                }
            };
            if id < min {
                return Err(AnalysisError::input(format!(
                    "--shard auto: SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
                )));
            }
            (id - min + 1, n)
        } else if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or_else(|| {
                AnalysisError::input(
                    "--shard auto: JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job): give the Job's completions as --shard-count",
                )
            })?;
            (i + 1, n)
        } else {
            return Err(AnalysisError::input(
                "--shard auto: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) is set",
            ));
        };
        Self::parse(&format!("{index}/{n}"), runs)
    }

    /// `--shard i/n` or `--shard auto` (from the process environment).
    pub fn from_arg(text: &str, count: Option<u64>, runs: u64) -> Result<Self, AnalysisError> {
        if text.trim() == "auto" {
            Self::auto(|k| std::env::var(k).ok(), count, runs)
        } else {
            Self::parse(text, runs)
        }
    }

    pub fn range(&self) -> Range<u64> {
        self.first_run..self.end_run
    }

    /// Sort `parts` (named, each with its shard or `None` for a whole campaign) by their runs
    /// and check that they cover runs `0..runs` exactly once; `misfit` says what is wrong with
    /// a part whose own counts do not fit its shard's number of runs.
    pub fn check_cover<T>(
        parts: &mut [&(String, T)],
        runs: u64,
        shard: impl Fn(&T) -> Option<Shard>,
        misfit: impl Fn(&str, &T, u64) -> Option<String>,
    ) -> Result<(), AnalysisError> {
        let range = |t: &T| shard(t).map_or((0, runs), |s| (s.first_run, s.end_run));
        parts.sort_by_key(|(_, t)| range(t));
        let mut next = 0;
        for (name, t) in parts.iter() {
            let (a, b) = range(t);
            if a != next {
                return Err(AnalysisError::input(if a < next {
                    format!("{name} overlaps another part (runs {a}..{b})")
                } else {
                    format!("runs {next}..{a} are missing from the parts")
                }));
            }
            if let Some(why) = misfit(name, t, b - a) {
                return Err(AnalysisError::input(why));
            }
            next = b;
        }
        if next != runs {
            return Err(AnalysisError::input(format!(
                "runs {next}..{runs} are missing from the parts"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs() {
        let runs = 10;
        let mut next = 0;
        for i in 1..=3 {
            let s = Shard::parse(&format!("{i}/3"), runs).unwrap();
            assert_eq!(s.first_run, next);
            next = s.end_run;
        }
        assert_eq!(next, runs);
        assert!(Shard::parse("0/3", runs)
            .unwrap_err()
            .to_string()
            .contains("count from 1"));
        assert!(Shard::parse("4/3", 10).is_err());
    }
}
