//! Shards: which part of a run (a batch's trials, a synth set's images) one process does, as
//! `I/N` (0-based: the units whose position is I modulo N), given on the command line or taken
//! from the job engine that started the process (`--shard auto`).
//!
//! `auto` reads, in this order (the first whose variables are set wins):
//! - **`SIMGRASP_SHARD=I/N`**: simgrasp's own, set by hand; it wins over an engine's variables
//!   (which the engine sets on every job), so one failed Slurm array task can be resubmitted
//!   alone (`sbatch --array=2 --export=ALL,SIMGRASP_SHARD=2/4 ...`, as
//!   `scripts/slurm/submit --only-index` does), and a CI matrix sets it from its matrix values;
//! - **Slurm array jobs**: index `SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN`, count
//!   `SLURM_ARRAY_TASK_COUNT` (so `--array=1-4` and `--array=0-3` both give shards 0..4; an
//!   array with a step or gaps, `--array=0-6:2`, is refused, since its tasks would not cover
//!   every shard);
//! - **Kubernetes Indexed Jobs**: index `JOB_COMPLETION_INDEX`, count `SIMGRASP_SHARD_COUNT`
//!   (the Job's `completions`, which Kubernetes does not pass down itself).

use crate::util::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// One shard of a run: `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// How many shards the run is cut into.
    pub count: usize,
}

/// The most shards a run may be cut into.
pub const MAX_SHARDS: usize = 100_000;

impl Shard {
    /// The whole run.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// `I/N` with 0 <= I < N <= [`MAX_SHARDS`]; the message says what was expected.
    pub fn parse(text: &str) -> std::result::Result<Shard, String> {
        let bad = || format!("`{text}` is not I/N with 0 <= I < N <= {MAX_SHARDS}");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count || count > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether the unit at `position` (0-based, in the run's fixed order) is this shard's.
    pub fn holds(&self, position: usize) -> bool {
        position % self.count == self.index
    }

    /// The shard the job engine gave this process (see the module docs), read through `var`
    /// (`std::env::var` in the binary), and the engine's name; none set is an error naming the
    /// variables looked for.
    pub fn from_engine(var: impl Fn(&str) -> Option<String>) -> Result<(Shard, &'static str)> {
        let number = |name: &str| -> Result<Option<usize>> {
            match var(name) {
                None => Ok(None),
                Some(text) => text.trim().parse().map(Some).map_err(|_| {
                    Error::invalid("shard", format!("{name}={text:?} is not a whole number"))
                }),
            }
        };
        let check = |shard: Shard, engine: &str| -> Result<Shard> {
            if shard.count == 0 || shard.index >= shard.count || shard.count > MAX_SHARDS {
                return Err(Error::invalid(
                    "shard",
                    format!(
                        "{engine} gave shard {}/{}: expected 0 <= index < count <= {MAX_SHARDS}",
                        shard.index, shard.count
                    ),
                ));
            }
            Ok(shard)
        };
        if let Some(text) = var("SIMGRASP_SHARD") {
            let shard = Shard::parse(&text)
                .map_err(|e| Error::invalid("shard", format!("SIMGRASP_SHARD: {e}")))?;
            return Ok((shard, "SIMGRASP_SHARD variable"));
        }
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let max = number("SLURM_ARRAY_TASK_MAX")?;
            let count = number("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                Error::invalid(
                    "shard",
                    "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not",
                )
            })?;
            if let Some(max) = max
                && max.checked_sub(min).map(|span| span + 1) != Some(count)
            {
                return Err(Error::invalid(
                    "shard",
                    format!(
                        "the Slurm array {min}-{max} has {count} tasks: a step or gaps would leave shards undone; submit a contiguous --array (e.g. 0-{})",
                        count.saturating_sub(1)
                    ),
                ));
            }
            let index = id.checked_sub(min).ok_or_else(|| {
                Error::invalid(
                    "shard",
                    format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"),
                )
            })?;
            return Ok((check(Shard { index, count }, "Slurm")?, "Slurm array job"));
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = number("SIMGRASP_SHARD_COUNT")?.ok_or_else(|| {
                Error::invalid(
                    "shard",
                    "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job) but SIMGRASP_SHARD_COUNT is not: set it to the Job's completions",
                )
            })?;
            return Ok((
                check(Shard { index, count }, "Kubernetes")?,
                "Kubernetes Indexed Job",
            ));
        }
        Err(Error::invalid(
            "shard",
            "`auto` found no job engine: none of SLURM_ARRAY_TASK_ID (Slurm), JOB_COMPLETION_INDEX (Kubernetes) or SIMGRASP_SHARD=I/N is set; give --shard I/N",
        ))
    }
}

/// `--shard`: `I/N`, or `auto` to take it from the job engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardRequest {
    /// Given on the command line.
    Fixed(Shard),
    /// From the engine's environment variables ([`Shard::from_engine`]).
    Auto,
}

impl ShardRequest {
    /// Parses `I/N` or `auto` (clap's value parser for `--shard`).
    pub fn parse(text: &str) -> std::result::Result<Self, String> {
        if text.trim() == "auto" {
            return Ok(Self::Auto);
        }
        Shard::parse(text)
            .map(Self::Fixed)
            .map_err(|e| format!("{e}, or `auto`"))
    }

    /// The shard this process runs (the whole run for `None`), and for `auto` the engine it came
    /// from, read through `var`.
    pub fn resolve(
        request: Option<Self>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<(Shard, Option<&'static str>)> {
        Ok(match request {
            None => (Shard::WHOLE, None),
            Some(Self::Fixed(shard)) => (shard, None),
            Some(Self::Auto) => {
                let (shard, engine) = Shard::from_engine(var)?;
                (shard, Some(engine))
            }
        })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_request_is_fixed_or_auto() {
        let fixed = ShardRequest::parse("1/3").unwrap();
        assert_eq!(fixed, ShardRequest::Fixed(Shard { index: 1, count: 3 }));
        assert_eq!(ShardRequest::parse(" auto ").unwrap(), ShardRequest::Auto);
        assert!(
            ShardRequest::parse("3/3")
                .unwrap_err()
                .ends_with(", or `auto`")
        );
        let none = |_: &str| None;
        assert_eq!(
            ShardRequest::resolve(None, none).unwrap(),
            (Shard::WHOLE, None)
        );
        let env = |name: &str| (name == "SIMGRASP_SHARD").then(|| "2/4".to_string());
        let (shard, engine) = ShardRequest::resolve(Some(ShardRequest::Auto), env).unwrap();
        assert_eq!((shard.index, shard.count, engine.is_some()), (2, 4, true));
    }
    use std::collections::HashMap;

    fn engine(vars: &[(&str, &str)]) -> Result<(Shard, &'static str)> {
        let vars: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Shard::from_engine(|name| vars.get(name).cloned())
    }

    #[test]
    fn every_engine_gives_its_shard() {
        // Slurm `--array=1-4`, task 3: the third of four, index 2.
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        let (shard, name) = engine(&slurm).unwrap();
        assert_eq!(
            (shard, name),
            (Shard { index: 2, count: 4 }, "Slurm array job")
        );
        let k8s = [("JOB_COMPLETION_INDEX", "5"), ("SIMGRASP_SHARD_COUNT", "8")];
        assert_eq!(engine(&k8s).unwrap().0, Shard { index: 5, count: 8 });
        assert_eq!(
            engine(&[("SIMGRASP_SHARD", "1/3")]).unwrap().0,
            Shard { index: 1, count: 3 }
        );
        // SIMGRASP_SHARD, set by hand, wins over the engine's: one array task resubmitted alone
        // (`--array=2`: min 2, count 1) still runs shard 2 of 4.
        let alone = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "2"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
            ("SIMGRASP_SHARD", "2/4"),
        ];
        assert_eq!(
            engine(&alone).unwrap(),
            (Shard { index: 2, count: 4 }, "SIMGRASP_SHARD variable")
        );
    }

    #[test]
    fn what_cannot_be_a_shard_is_refused_by_name() {
        let message = |vars: &[(&str, &str)]| engine(vars).unwrap_err().to_string();
        assert!(message(&[]).contains("SLURM_ARRAY_TASK_ID"));
        assert!(message(&[("JOB_COMPLETION_INDEX", "0")]).contains("SIMGRASP_SHARD_COUNT"));
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert!(message(&stepped).contains("contiguous"));
        assert!(
            message(&[("JOB_COMPLETION_INDEX", "8"), ("SIMGRASP_SHARD_COUNT", "8")])
                .contains("8/8")
        );
        assert!(message(&[("SIMGRASP_SHARD", "x")]).contains("`x` is not I/N"));
        assert!(Shard::parse("3/3").is_err() && Shard::parse("0/0").is_err());
        assert_eq!(
            Shard::parse(" 2 / 5 ").unwrap(),
            Shard { index: 2, count: 5 }
        );
    }

    #[test]
    fn shards_partition_positions() {
        let count = 3;
        let mut owners = vec![0; 10];
        for index in 0..count {
            for (p, owner) in owners.iter_mut().enumerate() {
                *owner += usize::from(Shard { index, count }.holds(p));
            }
        }
        assert_eq!(owners, vec![1; 10]);
        assert!(Shard { index: 1, count: 3 }.holds(7) && !Shard { index: 1, count: 3 }.holds(8));
    }
}
