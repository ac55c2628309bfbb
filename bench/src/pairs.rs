//! Speed comparisons that survive the VM's drift: pairs of runs back to back, judged on the
//! median pair's ratio.

use crate::*;

/// Rounds of the two speed comparisons (transport and scheme) in the full bench: this VM's
/// speed drifts by 10-20 % within minutes, more than the 5 % a target resolves, so each
/// comparison is made of pairs run back to back and judged on the median pair's ratio.
pub(crate) const ROUNDS: usize = 5;

/// Pairs per speed comparison: [`ROUNDS`], or one for `--quick`.
pub(crate) fn rounds(quick: bool) -> usize {
    if quick { 1 } else { ROUNDS }
}

/// `rounds` pairs of runs `(a(r), b(r))`, one after the other, in the order run (of the
/// first failure, its message).
pub(crate) fn alternated(
    rounds: usize,
    mut a: impl FnMut(usize) -> Result<Coupled, String>,
    mut b: impl FnMut(usize) -> Result<Coupled, String>,
) -> Result<Vec<(Coupled, Coupled)>, String> {
    (0..rounds).map(|r| Ok((a(r)?, b(r)?))).collect()
}

/// The pair of the median `ratio` (the upper one of an even count; `pairs` not empty).
pub(crate) fn median_pair(
    pairs: &[(Coupled, Coupled)],
    ratio: impl Fn(&Coupled, &Coupled) -> f64,
) -> &(Coupled, Coupled) {
    let mut order: Vec<&(Coupled, Coupled)> = pairs.iter().collect();
    order.sort_by(|x, y| ratio(&x.0, &x.1).total_cmp(&ratio(&y.0, &y.1)));
    order[order.len() / 2]
}

/// The ratios of the `pairs` (in the order run) as "1.71, 1.76, 1.80".
pub(crate) fn ratios(
    pairs: &[(Coupled, Coupled)],
    ratio: impl Fn(&Coupled, &Coupled) -> f64,
) -> String {
    pairs
        .iter()
        .map(|(a, b)| format!("{:.3}", ratio(a, b)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A coupled run of the dilute scene, or why it failed.
#[cfg(test)]
mod tests {
    use super::*;

    /// A run of wall time `wall` (s); the rest does not matter to the pairs.
    fn run(wall: f64) -> Coupled {
        Coupled {
            eta: 1.0,
            stderr: 0.0,
            phi: 0.0,
            wall,
            compute: [0.0; 2],
            cpu: 0.0,
            stages: Vec::new(),
            diffusion: 0.0,
            step_over_response: 0.0,
        }
    }

    /// The pairs keep the order they ran in (numbering them after sorting by ratio would
    /// misreport which pair ran when), the median pair is picked by its ratio, and a failing
    /// run ends the comparison with its message.
    #[test]
    fn pairs_run_alternated_in_order_and_the_median_is_by_ratio() {
        let walls = [(6.0, 3.0), (6.0, 4.0), (6.0, 2.0), (6.0, 5.0), (6.0, 3.5)];
        let mut order = Vec::new();
        let pairs = alternated(
            walls.len(),
            |r| {
                order.push(format!("a{r}"));
                Ok(run(walls[r].0))
            },
            |r| Ok(run(walls[r].1)),
        )
        .unwrap();
        assert_eq!(order, ["a0", "a1", "a2", "a3", "a4"]);
        let speed_up = |a: &Coupled, b: &Coupled| a.wall / b.wall;
        assert_eq!(
            ratios(&pairs, speed_up),
            "2.000, 1.500, 3.000, 1.200, 1.714"
        );
        let (a, b) = median_pair(&pairs, speed_up);
        assert_eq!((a.wall, b.wall), (6.0, 3.5));
        let failed = alternated(
            3,
            |r| Ok(run(r as f64)),
            |r| {
                if r == 1 {
                    Err("run 1 failed".into())
                } else {
                    Ok(run(1.0))
                }
            },
        );
        assert_eq!(failed.err().as_deref(), Some("run 1 failed"));
        assert_eq!(rounds(true), 1);
        assert_eq!(rounds(false), ROUNDS);
    }
}
