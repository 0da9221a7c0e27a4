//! Ties of a least or largest criterion's members at a design ([`Criterion::tied_members`]),
//! where the criterion has a kink and its gradient, the active member's, is one side's rate.

use super::criterion::Aggregate;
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
    /// The first of the members it ties (at most [`NAMED_TIES`]).
    pub tied: Vec<String>,
    /// How many members it ties.
    pub tied_count: usize,
}

/// How many tied members a [`Tie`] names (a straight leg's samples tie by the hundred).
pub const NAMED_TIES: usize = 3;

impl Tie {
    /// The ties of `criteria` at the design of `values` under `selection`.
    pub fn of(criteria: &[Criterion], values: &Measures<f64>, selection: &Selection) -> Vec<Tie> {
        let tie = |c: &Criterion| {
            let members = c.members(values, selection);
            let tied = c.tied_members(&members);
            (!tied.is_empty()).then(|| Tie {
                criterion: *c,
                active: c.member_name(c.active(&members), selection),
                tied: tied.iter().take(NAMED_TIES).map(|&k| c.member_name(k, selection)).collect(),
                tied_count: tied.len(),
            })
        };
        criteria.iter().filter(|c| c.aggregate() != Aggregate::Single).filter_map(tie).collect()
    }

    /// One line for reports: `sensor_balance (sensor 1 over sensor 2 ties sensor 2 over sensor 1)`,
    /// `envelope.min.z (sample 0 ties sample 1, sample 2, sample 3 and 125 more)`.
    pub fn describe(&self) -> String {
        let more = match self.tied_count - self.tied.len() {
            0 => String::new(),
            n => format!(" and {n} more"),
        };
        format!("{} ({} ties {}{more})", self.criterion.name(), self.active, self.tied.join(", "))
    }
}
