//! Ties of a least or largest criterion's members at a design ([`Criterion::tied_members`]),
//! where the criterion has a kink and its gradient, the active member's, is one side's rate.

use super::measures::{Measures, Selection};
use super::Criterion;

/// A least or largest criterion whose active member ties others: it has a kink at the design,
/// and its gradient is the active member's, the rate to one side only.
#[derive(Clone, Debug, PartialEq)]
pub struct Tie {
    /// The criterion.
    pub criterion: Criterion,
    /// Its active member, whose gradient is reported (`sensor 1`, `element 3`, `sample 12`).
    pub active: String,
    /// The members it ties.
    pub tied: Vec<String>,
}

impl Tie {
    /// The ties of `criteria` at the design of `values` under `selection`.
    pub fn of(criteria: &[Criterion], values: &Measures<f64>, selection: &Selection) -> Vec<Tie> {
        let tie = |c: &Criterion| {
            let tied = c.tied_members(values, selection);
            let active = c.active(&c.members(values, selection));
            (!tied.is_empty()).then(|| Tie {
                criterion: *c,
                active: c.member_name(active, selection),
                tied: tied.iter().map(|&k| c.member_name(k, selection)).collect(),
            })
        };
        criteria.iter().filter_map(tie).collect()
    }

    /// One line for reports: `sensor_balance (sensor 1 over sensor 2 ties sensor 2 over sensor 1)`,
    /// at most three of the tied members named.
    pub fn describe(&self) -> String {
        let named: Vec<&str> = self.tied.iter().take(3).map(String::as_str).collect();
        let more = match self.tied.len() {
            n if n > 3 => format!(" and {} more", n - 3),
            _ => String::new(),
        };
        format!("{} ({} ties {}{more})", self.criterion.name(), self.active, named.join(", "))
    }
}
