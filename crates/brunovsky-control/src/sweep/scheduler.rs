//! The shard of this process from a cluster scheduler's array variables
//! (the CLI's `--shard auto`).
//!
//! | scheduler | index | count |
//! |---|---|---|
//! | Slurm job array (`sbatch --array=A-B[:S]`) | `(SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP` | `SLURM_ARRAY_TASK_COUNT` |
//! | Kubernetes Indexed Job | `JOB_COMPLETION_INDEX` | given (`--shards N`, the Job's `completions`) |
//! | AWS Batch array job | `AWS_BATCH_JOB_ARRAY_INDEX` | `AWS_BATCH_JOB_ARRAY_SIZE` (or given) |
//!
//! A Slurm array must be one range `A-B` or `A-B:S` (a throttle `%M` is fine):
//! then the task ids are `A, A+S, …, A+(COUNT-1) S` and the shard index is the
//! task's position in that list, whatever `A` and `S` are. An irregular list
//! (`--array=1,3,8`) is refused, since its ids do not map onto `0..COUNT`.

use super::{Shard, ShardMode};
use crate::error::ControlError;

/// Where [`scheduler_shard`] found the shard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheduler {
    /// A Slurm job array.
    Slurm,
    /// A Kubernetes Job with `completionMode: Indexed`.
    KubernetesIndexedJob,
    /// An AWS Batch array job.
    AwsBatch,
}

impl Scheduler {
    /// The variable that marks this scheduler's array task.
    pub fn index_variable(&self) -> &'static str {
        match self {
            Scheduler::Slurm => "SLURM_ARRAY_TASK_ID",
            Scheduler::KubernetesIndexedJob => "JOB_COMPLETION_INDEX",
            Scheduler::AwsBatch => "AWS_BATCH_JOB_ARRAY_INDEX",
        }
    }
}

/// Every variable [`scheduler_shard`] reads (clear them all to test it in isolation).
pub const SCHEDULER_VARIABLES: [&str; 8] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
    "SLURM_ARRAY_TASK_COUNT",
    "JOB_COMPLETION_INDEX",
    "AWS_BATCH_JOB_ARRAY_INDEX",
    "AWS_BATCH_JOB_ARRAY_SIZE",
];

/// The strided shard `(index, count)` of this array task, read through
/// `var` (e.g. `|k| std::env::var(k).ok()`; empty values count as unset),
/// with `shards` the count where the scheduler does not say it (required for a
/// Kubernetes Indexed Job; checked against the scheduler's count otherwise).
///
/// # Errors
/// [`ControlError::NoScheduler`] when no scheduler's index variable is set;
/// [`ControlError::SchedulerVariable`] when a variable is not a whole number,
/// the index is outside `0..count`, the count is missing or disagrees with
/// `shards`, the Slurm array is not one range, or more than one scheduler's
/// variables are set.
///
/// # Examples
/// ```
/// use brunovsky_control::{scheduler_shard, Scheduler};
/// // sbatch --array=1-7:2 (ids 1, 3, 5, 7): the task with id 5 is shard 2 of 4
/// let env = |k: &str| match k {
///     "SLURM_ARRAY_TASK_ID" => Some("5".to_string()),
///     "SLURM_ARRAY_TASK_MIN" => Some("1".into()),
///     "SLURM_ARRAY_TASK_MAX" => Some("7".into()),
///     "SLURM_ARRAY_TASK_STEP" => Some("2".into()),
///     "SLURM_ARRAY_TASK_COUNT" => Some("4".into()),
///     _ => None,
/// };
/// let (shard, from) = scheduler_shard(env, None).unwrap();
/// assert_eq!((shard.index(), shard.count(), from), (2, 4, Scheduler::Slurm));
/// ```
pub fn scheduler_shard(
    var: impl Fn(&str) -> Option<String>,
    shards: Option<usize>,
) -> Result<(Shard, Scheduler), ControlError> {
    let get = |k: &str| var(k).filter(|v| !v.trim().is_empty());
    let present: Vec<Scheduler> = [
        Scheduler::Slurm,
        Scheduler::KubernetesIndexedJob,
        Scheduler::AwsBatch,
    ]
    .into_iter()
    .filter(|s| get(s.index_variable()).is_some())
    .collect();
    let scheduler = match present.as_slice() {
        [] => {
            return Err(ControlError::NoScheduler {
                looked_for: "SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX, AWS_BATCH_JOB_ARRAY_INDEX".into(),
            });
        }
        [one] => *one,
        several => {
            let names: Vec<&str> = several.iter().map(|s| s.index_variable()).collect();
            let values: Vec<String> = names.iter().map(|n| get(n).unwrap_or_default()).collect();
            return Err(ControlError::SchedulerVariable {
                variable: names.join(", "),
                value: values.join(", "),
                valid: "the variables of more than one scheduler are set; unset all but one".into(),
            });
        }
    };
    let number = |k: &str| -> Result<Option<usize>, ControlError> {
        get(k)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| ControlError::SchedulerVariable {
                        variable: k.into(),
                        value: v.clone(),
                        valid: "expected a whole number >= 0".into(),
                    })
            })
            .transpose()
    };
    let required = |k: &str, why: &str| -> Result<usize, ControlError> {
        number(k)?.ok_or_else(|| ControlError::SchedulerVariable {
            variable: k.into(),
            value: String::new(),
            valid: format!("unset; {why}"),
        })
    };
    let id_var = scheduler.index_variable();
    let id = required(id_var, "")?;
    let (index, count) = match scheduler {
        Scheduler::Slurm => {
            let why = "Slurm sets it in every array task; is this an `sbatch --array` job?";
            let min = required("SLURM_ARRAY_TASK_MIN", why)?;
            let count = required("SLURM_ARRAY_TASK_COUNT", why)?;
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
            let max = number("SLURM_ARRAY_TASK_MAX")?;
            if step == 0 || count == 0 {
                return Err(ControlError::SchedulerVariable {
                    variable: "SLURM_ARRAY_TASK_STEP, SLURM_ARRAY_TASK_COUNT".into(),
                    value: format!("{step}, {count}"),
                    valid: "expected a step and a count >= 1".into(),
                });
            }
            let regular = id >= min
                && (id - min) % step == 0
                && (id - min) / step < count
                && max.is_none_or(|m| {
                    Some(m) == (count - 1).checked_mul(step).and_then(|d| d.checked_add(min))
                });
            if !regular {
                return Err(ControlError::SchedulerVariable {
                    variable: "SLURM_ARRAY_TASK_ID/MIN/MAX/STEP/COUNT".into(),
                    value: format!(
                        "{id}/{min}/{}/{step}/{count}",
                        max.map(|m| m.to_string()).unwrap_or_else(|| "unset".into())
                    ),
                    valid: "the array must be one range `--array=A-B` or `A-B:S` (ids MIN, MIN+STEP, …, MAX; \
                            COUNT of them); a list such as `--array=1,3,8` cannot be mapped onto shards 0..COUNT"
                        .into(),
                });
            }
            ((id - min) / step, count)
        }
        Scheduler::KubernetesIndexedJob => {
            let count = shards.ok_or_else(|| ControlError::SchedulerVariable {
                variable: id_var.into(),
                value: id.to_string(),
                valid: "a Kubernetes Indexed Job does not tell the count: give --shards N \
                        (the Job's .spec.completions)"
                    .into(),
            })?;
            (id, count)
        }
        Scheduler::AwsBatch => match (number("AWS_BATCH_JOB_ARRAY_SIZE")?, shards) {
            (Some(size), _) => (id, size),
            (None, Some(n)) => (id, n),
            (None, None) => {
                return Err(ControlError::SchedulerVariable {
                    variable: "AWS_BATCH_JOB_ARRAY_SIZE".into(),
                    value: String::new(),
                    valid: "unset; give --shards N (the array job's size)".into(),
                });
            }
        },
    };
    if let Some(n) = shards
        && n != count
    {
        return Err(ControlError::SchedulerVariable {
            variable: format!("{} (with --shards {n})", scheduler.index_variable()),
            value: id.to_string(),
            valid: format!("the scheduler runs {count} tasks but --shards says {n}; make them agree"),
        });
    }
    if count == 0 || index >= count {
        return Err(ControlError::SchedulerVariable {
            variable: id_var.into(),
            value: id.to_string(),
            valid: format!("expected an index in 0..{count} (the shard count)"),
        });
    }
    Ok((Shard::new(index, count, ShardMode::Strided)?, scheduler))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> + use<> {
        let owned: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k: &str| owned.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone())
    }

    fn slurm(id: usize, min: usize, step: usize, count: usize) -> impl Fn(&str) -> Option<String> {
        let max = (min + (count - 1) * step).to_string();
        let (id, min, step, count) = (
            id.to_string(),
            min.to_string(),
            step.to_string(),
            count.to_string(),
        );
        env(&[
            ("SLURM_ARRAY_TASK_ID", &id),
            ("SLURM_ARRAY_TASK_MIN", &min),
            ("SLURM_ARRAY_TASK_MAX", &max),
            ("SLURM_ARRAY_TASK_STEP", &step),
            ("SLURM_ARRAY_TASK_COUNT", &count),
        ])
    }

    #[test]
    fn slurm_ranges_map_their_ids_onto_0_to_count() {
        // --array=10-40:10: ids 10, 20, 30, 40
        for (k, id) in [10, 20, 30, 40].into_iter().enumerate() {
            let (s, from) = scheduler_shard(slurm(id, 10, 10, 4), None).unwrap();
            assert_eq!((s.index(), s.count(), from), (k, 4, Scheduler::Slurm));
        }
        // --array=0-3 agrees with --shards 4, disagrees with --shards 3
        assert_eq!(scheduler_shard(slurm(3, 0, 1, 4), Some(4)).unwrap().0.index(), 3);
        let e = scheduler_shard(slurm(3, 0, 1, 4), Some(3))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--shards 3") && e.contains("4 tasks"), "{e}");
        // an id off the range's step, and an irregular list
        let e = scheduler_shard(slurm(15, 10, 10, 4), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("one range"), "{e}");
        let irregular = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "8"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]);
        assert!(
            scheduler_shard(irregular, None)
                .unwrap_err()
                .to_string()
                .contains("1,3,8")
        );
        let no_count = env(&[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "0")]);
        let e = scheduler_shard(no_count, None).unwrap_err().to_string();
        assert!(
            e.contains("SLURM_ARRAY_TASK_COUNT") && e.contains("sbatch --array"),
            "{e}"
        );
    }

    #[test]
    fn kubernetes_needs_the_count_and_aws_reads_it() {
        let k8s = env(&[("JOB_COMPLETION_INDEX", "2")]);
        let e = scheduler_shard(&k8s, None).unwrap_err().to_string();
        assert!(
            e.contains("JOB_COMPLETION_INDEX=2") && e.contains("--shards N"),
            "{e}"
        );
        let (s, from) = scheduler_shard(&k8s, Some(5)).unwrap();
        assert_eq!(
            (s.index(), s.count(), from),
            (2, 5, Scheduler::KubernetesIndexedJob)
        );
        assert!(
            scheduler_shard(&k8s, Some(2))
                .unwrap_err()
                .to_string()
                .contains("0..2")
        );
        let aws = env(&[
            ("AWS_BATCH_JOB_ARRAY_INDEX", "6"),
            ("AWS_BATCH_JOB_ARRAY_SIZE", "7"),
        ]);
        let (s, from) = scheduler_shard(&aws, None).unwrap();
        assert_eq!((s.index(), s.count(), from), (6, 7, Scheduler::AwsBatch));
        let e = scheduler_shard(env(&[("AWS_BATCH_JOB_ARRAY_INDEX", "6")]), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("AWS_BATCH_JOB_ARRAY_SIZE"), "{e}");
    }

    #[test]
    fn none_several_or_garbage_are_named() {
        let e = scheduler_shard(env(&[]), None).unwrap_err().to_string();
        assert!(
            e.contains("SLURM_ARRAY_TASK_ID") && e.contains("JOB_COMPLETION_INDEX"),
            "{e}"
        );
        // empty values count as unset
        assert!(matches!(
            scheduler_shard(env(&[("JOB_COMPLETION_INDEX", " ")]), Some(2)),
            Err(ControlError::NoScheduler { .. })
        ));
        let both = env(&[("JOB_COMPLETION_INDEX", "1"), ("AWS_BATCH_JOB_ARRAY_INDEX", "1")]);
        let e = scheduler_shard(both, Some(2)).unwrap_err().to_string();
        assert!(e.contains("more than one scheduler"), "{e}");
        let e = scheduler_shard(env(&[("JOB_COMPLETION_INDEX", "x1")]), Some(2))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("JOB_COMPLETION_INDEX=x1") && e.contains("whole number"),
            "{e}"
        );
    }
}
