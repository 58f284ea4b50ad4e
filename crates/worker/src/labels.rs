//! Labels a worker reports at registration, so an operator can tell which
//! scheduler allocation a lease went to.

use std::collections::BTreeMap;

/// Environment variables copied into labels, with the label name each gets.
const SCHEDULER_VARIABLES: [(&str, &str); 3] = [
    ("SLURM_JOB_ID", "slurm_job_id"),
    ("SLURM_ARRAY_JOB_ID", "slurm_array_job_id"),
    ("SLURM_ARRAY_TASK_ID", "slurm_array_task_id"),
];

/// Scheduler labels found through `lookup` (normally `std::env::var`); unset
/// or empty variables give no label.
pub fn scheduler_labels(lookup: impl Fn(&str) -> Option<String>) -> BTreeMap<String, String> {
    SCHEDULER_VARIABLES
        .iter()
        .filter_map(|(var, label)| {
            lookup(var)
                .filter(|v| !v.trim().is_empty())
                .map(|v| (label.to_string(), v.trim().to_string()))
        })
        .collect()
}

/// Scheduler labels of the current process environment.
pub fn from_environment() -> BTreeMap<String, String> {
    scheduler_labels(|name| std::env::var(name).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_array_variables_become_labels() {
        let env = |name: &str| match name {
            "SLURM_JOB_ID" => Some("4242".to_string()),
            "SLURM_ARRAY_TASK_ID" => Some(" 7 ".to_string()),
            "SLURM_ARRAY_JOB_ID" => Some(String::new()),
            _ => None,
        };
        let labels = scheduler_labels(env);
        assert_eq!(labels.get("slurm_job_id").map(String::as_str), Some("4242"));
        assert_eq!(
            labels.get("slurm_array_task_id").map(String::as_str),
            Some("7")
        );
        assert!(
            !labels.contains_key("slurm_array_job_id"),
            "empty values are skipped"
        );
    }

    #[test]
    fn outside_slurm_there_are_no_labels() {
        assert!(scheduler_labels(|_| None).is_empty());
    }
}
