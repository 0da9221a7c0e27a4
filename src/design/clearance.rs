//! The smallest clearance of a centreline: the closest pair of its samples that are far apart
//! along it (the tube coming back towards itself), found exactly without forming every pair.

use nalgebra::Vector3;

/// Consecutive samples per chunk, and chunks per group, of [`clearance_pair`]'s search.
const CHUNK: usize = 16;

/// A run of consecutive samples (`range`) inside a bounding sphere.
struct Bounded {
    range: std::ops::Range<usize>,
    centre: Vector3<f64>,
    radius: f64,
}

impl Bounded {
    /// The run of samples `range`.
    fn samples(points: &[(f64, Vector3<f64>)], range: std::ops::Range<usize>) -> Self {
        let centre = points[range.clone()].iter().fold(Vector3::zeros(), |c, (_, x)| c + x) / range.len() as f64;
        let radius = points[range.clone()].iter().fold(0.0_f64, |r, (_, x)| r.max((x - centre).norm()));
        Bounded { range, centre, radius }
    }

    /// The runs `parts` (consecutive) as one.
    fn union(parts: &[Bounded]) -> Self {
        let centre = parts.iter().fold(Vector3::zeros(), |c, p| c + p.centre) / parts.len() as f64;
        let radius = parts.iter().fold(0.0_f64, |r, p| r.max((p.centre - centre).norm() + p.radius));
        Bounded { range: parts[0].range.start..parts[parts.len() - 1].range.end, centre, radius }
    }

    /// Whether no pair of samples of `self` and `other` (later or the same) can qualify or beat
    /// `best`: their spheres are at least `best` apart, or at least half their largest distance
    /// along the centreline.
    fn skip(&self, other: &Bounded, points: &[(f64, Vector3<f64>)], best: Option<f64>) -> bool {
        let apart = (self.centre - other.centre).norm();
        // A lower bound of every gap between the two runs, less a margin for its rounding.
        let lower = (apart - self.radius - other.radius) * (1.0 - 1e-12) - 1e-12 * (self.radius + other.radius);
        let along = points[other.range.end - 1].0 - points[self.range.start].0;
        lower >= 0.5 * along || best.is_some_and(|b| lower > b)
    }
}

/// The sample pair `(i, j, gap)` of the smallest clearance: the least `|x_i - x_j|` over pairs
/// closer than half their distance along the centreline, `|x_i - x_j| < (t_j - s_i) / 2` (none
/// for a tube that never comes back towards itself); of equal gaps, the first pair `(i, j)`.
///
/// Exact, and much cheaper than all pairs: the samples are taken in chunks of 16 (`CHUNK`), and
/// the chunks in groups of 16, each with a bounding sphere; a pair of groups, then of chunks,
/// that no pair of samples in them can qualify for or beat the best gap so far
/// (`Bounded::skip`) is skipped whole.
pub fn clearance_pair(points: &[(f64, Vector3<f64>)]) -> Option<(usize, usize, f64)> {
    let chunks: Vec<Bounded> = (0..points.len())
        .step_by(CHUNK)
        .map(|first| Bounded::samples(points, first..(first + CHUNK).min(points.len())))
        .collect();
    let groups: Vec<(usize, Bounded)> =
        chunks.chunks(CHUNK).enumerate().map(|(g, parts)| (g * CHUNK, Bounded::union(parts))).collect();
    let mut best: Option<(usize, usize, f64)> = None;
    let better = |gap: f64, i: usize, j: usize, best: Option<(usize, usize, f64)>| {
        best.is_none_or(|(bi, bj, b)| gap < b || (gap == b && (i, j) < (bi, bj)))
    };
    let gap = |best: Option<(usize, usize, f64)>| best.map(|(_, _, b)| b);
    for (a, (first_chunk, first_group)) in groups.iter().enumerate() {
        for (second_chunk, second_group) in &groups[a..] {
            if first_group.skip(second_group, points, gap(best)) {
                continue;
            }
            let seconds = *second_chunk..(*second_chunk + CHUNK).min(chunks.len());
            for c in *first_chunk..(*first_chunk + CHUNK).min(chunks.len()) {
                for second in &chunks[seconds.start.max(c)..seconds.end] {
                    let first = &chunks[c];
                    if first.skip(second, points, gap(best)) {
                        continue;
                    }
                    for i in first.range.clone() {
                        let (s, x) = &points[i];
                        for j in second.range.clone().filter(|&j| j > i) {
                            let (t, y) = &points[j];
                            let gap = (x - y).norm();
                            if gap < 0.5 * (t - s) && better(gap, i, j, best) {
                                best = Some((i, j, gap));
                            }
                        }
                    }
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition: every pair.
    fn all_pairs(points: &[(f64, Vector3<f64>)]) -> Option<(usize, usize, f64)> {
        let mut best: Option<(usize, usize, f64)> = None;
        for (i, (s, x)) in points.iter().enumerate() {
            for (j, (t, y)) in points.iter().enumerate().skip(i + 1) {
                let gap = (x - y).norm();
                if gap < 0.5 * (t - s) && best.is_none_or(|b| gap < b.2) {
                    best = Some((i, j, gap));
                }
            }
        }
        best
    }

    #[test]
    fn the_chunked_search_finds_the_pair_of_every_pair() {
        // Random walks with smooth turns, some of which come back towards themselves, and a
        // straight line (no pair qualifies); arc length from the chords.
        let mut seed = 12345_u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut coming_back = 0;
        for case in 0..60 {
            let count = 20 + case * 25;
            let (mut x, mut heading, mut t) = (Vector3::zeros(), Vector3::x(), 0.0);
            let mut points = vec![(0.0, x)];
            let turn = if case == 0 { 0.0 } else { 0.4 + case as f64 * 0.01 };
            for _ in 1..count {
                heading = (heading + Vector3::new(uniform(), uniform(), uniform()) * turn).normalize();
                let step = 0.01 * (1.0 + 0.5 * uniform());
                x += heading * step;
                t += step;
                points.push((t, x));
            }
            let expected = all_pairs(&points);
            coming_back += usize::from(expected.is_some());
            assert_eq!(clearance_pair(&points), expected, "case {case}");
        }
        assert!(coming_back >= 30, "only {coming_back} of 60 walks come back towards themselves");
    }
}
