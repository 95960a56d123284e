//! The outcome of a conformance run: one line per check, with the contract
//! section it tests.

use serde_json::json;

/// A check's identity: short name, the contract section it tests, what it checks.
pub(crate) type Id = (&'static str, &'static str, &'static str);

/// One check of the contract.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Short name, e.g. `seq`.
    pub id: &'static str,
    /// The section of docs/ipc.md (or docs/design.md) it tests, e.g. `ipc §5.2`.
    pub section: &'static str,
    /// What it checks, in words.
    pub what: &'static str,
    /// Whether the candidate passed; `None`: not run (an earlier check it needs
    /// failed).
    pub passed: Option<bool>,
    /// What was seen.
    pub detail: String,
}

/// Every check of one run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// The stage checked.
    pub stage: String,
    /// The checks, in the order run.
    pub checks: Vec<Check>,
}

impl Report {
    /// An empty report for `stage`.
    pub fn new(stage: &str) -> Self {
        Self {
            stage: stage.to_string(),
            checks: Vec::new(),
        }
    }

    /// Records each of `ids` as not run, saying why.
    pub fn not_run(&mut self, ids: impl IntoIterator<Item = Id>, why: &str) {
        for id in ids {
            self.add(id, None, why);
        }
    }

    /// Records a check.
    pub fn add(
        &mut self,
        (id, section, what): Id,
        passed: Option<bool>,
        detail: impl Into<String>,
    ) {
        self.checks.push(Check {
            id,
            section,
            what,
            passed,
            detail: detail.into(),
        });
    }

    /// Whether every check ran and passed.
    pub fn passed(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(|c| c.passed == Some(true))
    }

    /// The check `id`'s verdict.
    pub fn verdict(&self, id: &str) -> Option<Option<bool>> {
        self.checks.iter().find(|c| c.id == id).map(|c| c.passed)
    }

    /// Prints the table (or one JSON object).
    pub fn print(&self, json: bool) {
        if json {
            let checks: Vec<_> = self
                .checks
                .iter()
                .map(|c| {
                    json!({"id": c.id, "section": c.section, "what": c.what,
                           "passed": c.passed, "detail": c.detail})
                })
                .collect();
            println!(
                "{}",
                json!({"stage": self.stage, "passed": self.passed(), "checks": checks})
            );
            return;
        }
        println!("vctp conform {}", self.stage);
        for c in &self.checks {
            let v = match c.passed {
                Some(true) => "pass",
                Some(false) => "FAIL",
                None => "skip",
            };
            println!("  {v:<4}  {:<14} {:<12} {}", c.id, c.section, c.what);
            if !c.detail.is_empty() {
                println!("  {:<4}  {:<14} {:<12} → {}", "", "", "", c.detail);
            }
        }
        let n = self
            .checks
            .iter()
            .filter(|c| c.passed == Some(true))
            .count();
        println!(
            "{}: {n} of {} checks passed",
            if self.passed() {
                "conforms"
            } else {
                "does not conform"
            },
            self.checks.len()
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_passes_only_when_every_check_ran_and_passed() {
        let mut r = Report::default();
        assert!(!r.passed());
        r.add(("a", "ipc §1", "x"), Some(true), "");
        assert!(r.passed());
        r.add(("b", "ipc §2", "y"), None, "not run");
        assert!(!r.passed());
        assert_eq!(r.verdict("b"), Some(None));
        assert_eq!(r.verdict("c"), None);
    }
}
