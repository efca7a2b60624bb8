//! The time-vs-error sweep: the points `cargo bench --bench tradeoff` measures,
//! shared with the tests that check the defaults against the `plain` ones.
#![forbid(unsafe_code)]

use serde::Serialize;

use crate::view::{RenderSettings, Strategy};

/// One setting of a strategy's knobs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The strategy.
    pub strategy: Strategy,
    /// Hit threshold (absolute for plain, pixel footprints otherwise).
    pub eps: f32,
    /// Step cap for primary rays.
    pub max_steps: u32,
    /// Relaxation factor.
    pub omega: f32,
}

impl SweepPoint {
    /// The strategy's defaults.
    #[must_use]
    pub fn default_of(strategy: Strategy) -> Self {
        let (eps, max_steps, omega) = strategy.defaults();
        Self { strategy, eps, max_steps, omega }
    }

    /// Sets these knobs in `settings`.
    pub fn apply(&self, settings: &mut RenderSettings) {
        settings.strategy = self.strategy;
        settings.eps = self.eps;
        settings.max_steps = self.max_steps;
        settings.omega = self.omega;
    }

    /// A short label, e.g. `relaxed eps=0.25 steps=128 ω=1.6`.
    #[must_use]
    pub fn label(&self) -> String {
        format!("{} eps={} steps={} ω={}", self.strategy.name(), self.eps, self.max_steps, self.omega)
    }
}

/// The `plain` points: the lecture's loop over absolute thresholds and step caps.
#[must_use]
pub fn plain_grid() -> Vec<SweepPoint> {
    let mut v = Vec::new();
    for eps in [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5] {
        for max_steps in [64, 128, 256, 512, 1024] {
            v.push(SweepPoint { strategy: Strategy::Plain, eps, max_steps, omega: 1.0 });
        }
    }
    v
}

/// Every point of the sweep; `fast` keeps a few per strategy.
#[must_use]
pub fn grid(fast: bool) -> Vec<SweepPoint> {
    if fast {
        let p = |strategy, eps, max_steps, omega| SweepPoint { strategy, eps, max_steps, omega };
        return vec![
            p(Strategy::Plain, 1e-2, 128, 1.0),
            p(Strategy::Plain, 1e-3, 128, 1.0),
            p(Strategy::Plain, 1e-4, 512, 1.0),
            p(Strategy::Relative, 0.25, 256, 1.0),
            p(Strategy::Relative, 1.0, 64, 1.0),
            p(Strategy::Relaxed, 0.25, 256, 1.2),
            p(Strategy::Relaxed, 0.5, 64, 1.8),
            p(Strategy::Enhanced, 0.25, 256, 1.9),
            p(Strategy::Enhanced, 0.5, 64, 1.6),
        ];
    }
    let mut v = plain_grid();
    for eps in [0.1, 0.25, 0.5] {
        for max_steps in [64, 128, 256] {
            v.push(SweepPoint { strategy: Strategy::Relative, eps, max_steps, omega: 1.0 });
            for omega in [1.2, 1.6, 1.9] {
                v.push(SweepPoint { strategy: Strategy::Relaxed, eps, max_steps, omega });
            }
            for omega in [1.6, 1.9] {
                v.push(SweepPoint { strategy: Strategy::Enhanced, eps, max_steps, omega });
            }
        }
    }
    v
}

/// The points of `points` not dominated by another: no other is at most as slow
/// and at most as wrong, and better in one. `cost` and `error` give each point's
/// coordinates; the result is sorted by cost.
#[must_use]
pub fn pareto_front<T>(points: &[T], cost: impl Fn(&T) -> f64, error: impl Fn(&T) -> f64) -> Vec<usize> {
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let (ci, ei) = (cost(&points[i]), error(&points[i]));
            !points.iter().any(|q| {
                let (c, e) = (cost(q), error(q));
                c <= ci && e <= ei && (c < ci || e < ei)
            })
        })
        .collect();
    front.sort_by(|&a, &b| cost(&points[a]).total_cmp(&cost(&points[b])));
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_drops_dominated_points() {
        let pts = [(1.0, 5.0), (2.0, 2.0), (3.0, 3.0), (4.0, 1.0), (2.0, 6.0)];
        assert_eq!(pareto_front(&pts, |p| p.0, |p| p.1), vec![0, 1, 3]);
    }

    #[test]
    fn every_default_is_in_the_full_grid() {
        let g = grid(false);
        for s in Strategy::ALL {
            assert!(g.contains(&SweepPoint::default_of(s)), "{s:?}");
        }
    }
}
