//! `--shard auto`: the shard of a task of a Slurm job array or a Kubernetes Indexed Job, from
//! the scheduler's variables, and an error naming them when they are missing or make no shard.

use petrel_sim::sweep::{Shard, ShardError, ShardSpec};

fn from(vars: &[(&str, &str)], count: Option<usize>) -> Result<Shard, ShardError> {
    let vars: Vec<(String, String)> = vars
        .iter()
        .map(|(k, v)| ((*k).to_string(), (*v).to_string()))
        .collect();
    Shard::from_scheduler(
        |name| vars.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone()),
        count,
    )
}

fn shard(index: usize, count: usize) -> Shard {
    Shard { index, count }
}

#[test]
fn slurm_arrays_number_their_tasks_from_min_in_steps() {
    // --array=0-3
    let zero = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ];
    assert_eq!(from(&zero, None), Ok(shard(2, 4)));
    // --array=1-4, without the count: (MAX − MIN) + 1 tasks.
    let one = [
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "4"),
    ];
    assert_eq!(from(&one, None), Ok(shard(2, 4)));
    // --array=0-12:4 is the tasks 0, 4, 8 and 12.
    let stepped = [
        ("SLURM_ARRAY_TASK_ID", "8"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_MAX", "12"),
        ("SLURM_ARRAY_TASK_STEP", "4"),
    ];
    assert_eq!(from(&stepped, None), Ok(shard(2, 4)));
    // --shard-count may repeat the array's size, not contradict it.
    assert_eq!(from(&zero, Some(4)), Ok(shard(2, 4)));
    assert_eq!(
        from(&zero, Some(5)),
        Err(ShardError::CountMismatch { given: 5, array: 4 })
    );
}

#[test]
fn a_slurm_task_that_is_no_shard_is_refused() {
    // --array=1,3,5: three tasks that are not MIN to MAX in one step.
    let list = [
        ("SLURM_ARRAY_TASK_ID", "5"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "5"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    let e = from(&list, None).unwrap_err();
    assert!(
        matches!(
            e,
            ShardError::NotAShard {
                task: 5,
                count: 3,
                ..
            }
        ),
        "{e}"
    );
    let none = [("SLURM_ARRAY_TASK_ID", "0")];
    let e = from(&none, None).unwrap_err();
    assert_eq!(e, ShardError::NoSlurmCount);
    assert!(e.to_string().contains("SLURM_ARRAY_TASK_COUNT"), "{e}");
    let e = from(
        &[
            ("SLURM_ARRAY_TASK_ID", "two"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
        None,
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "SLURM_ARRAY_TASK_ID = \"two\" is not a whole number"
    );
}

#[test]
fn kubernetes_indexed_jobs_take_their_count_from_the_flag_or_the_manifest() {
    let pod = [("JOB_COMPLETION_INDEX", "3"), ("PETREL_SHARD_COUNT", "4")];
    assert_eq!(from(&pod, None), Ok(shard(3, 4)));
    assert_eq!(from(&pod[..1], Some(4)), Ok(shard(3, 4)));
    let e = from(&pod[..1], None).unwrap_err();
    assert_eq!(e, ShardError::NoIndexedCount);
    assert!(
        e.to_string().contains("--shard-count") && e.to_string().contains("PETREL_SHARD_COUNT"),
        "{e}"
    );
    let e = from(&[("JOB_COMPLETION_INDEX", "4")], Some(4)).unwrap_err();
    assert!(
        matches!(
            e,
            ShardError::NotAShard {
                task: 4,
                count: 4,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn without_a_scheduler_the_error_names_what_it_looked_for() {
    let e = from(&[], None).unwrap_err();
    assert_eq!(e, ShardError::NoScheduler);
    let text = e.to_string();
    assert!(
        text.contains("SLURM_ARRAY_TASK_ID") && text.contains("JOB_COMPLETION_INDEX"),
        "{text}"
    );
}

#[test]
fn the_shard_flag_reads_auto_or_i_of_n() {
    assert_eq!("auto".parse(), Ok(ShardSpec::Auto));
    assert_eq!(
        "1/4".parse(),
        Ok(ShardSpec::Given(Shard { index: 1, count: 4 }))
    );
    assert!("4/4".parse::<ShardSpec>().unwrap_err().contains("or auto"));
}
