//! The design: which parameter values each case runs with.
//!
//! - **grid**: every combination of the axes' values (a min/max axis contributes `steps`
//!   evenly spaced points), the last axis varying fastest;
//! - **random**: `samples` points, each axis drawn uniformly (a listed axis picks a value);
//! - **latin-hypercube**: `samples` points; each axis is cut into `samples` equal strata, each
//!   stratum is used once (a seeded random permutation per axis) with a uniform draw inside it
//!   (a listed axis maps the stratum onto its values).
//!
//! Each design point runs `replicates` times, replicate r with scenario seed `seed + r`: the
//! same r means the same floor-friction draw and sensor noise at every design point (common
//! random numbers), so differences between points are the parameters' doing. Sampling uses
//! its own seeded generator, so the case list is a function of the study file alone.

use super::file::{AxisRange, Method, Study};
use super::Case;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

/// How many cases [`cases`] makes (design points × replicates), without making them; `None`
/// past `usize`.
pub fn case_count(study: &Study) -> Option<usize> {
    let points = if study.axes.is_empty() {
        1
    } else {
        match study.method {
            Method::Grid => study.axes.iter().try_fold(1usize, |n, a| {
                n.checked_mul(match &a.range {
                    AxisRange::Values(v) => v.len(),
                    AxisRange::Range { steps, .. } => *steps,
                })
            })?,
            Method::Random | Method::LatinHypercube => study.samples,
        }
    };
    points.checked_mul(study.replicates)
}

/// Every case of `study`, in id order (id = point × replicates + replicate).
pub fn cases(study: &Study) -> Vec<Case> {
    let points = points(study);
    let mut out = Vec::with_capacity(points.len() * study.replicates);
    for (p, params) in points.into_iter().enumerate() {
        for r in 0..study.replicates {
            out.push(Case {
                id: (p * study.replicates + r) as u64,
                point: p as u64,
                replicate: r as u64,
                seed: study.seed.wrapping_add(r as u64),
                params: params.clone(),
            });
        }
    }
    out
}

fn grid_values(range: &AxisRange) -> Vec<toml::Value> {
    match range {
        AxisRange::Values(v) => v.clone(),
        AxisRange::Range {
            min,
            max,
            integer,
            steps,
        } => (0..*steps)
            .map(|k| {
                let x = min + (max - min) * k as f64 / (*steps - 1) as f64;
                value_of(x, *integer)
            })
            .collect(),
    }
}

fn value_of(x: f64, integer: bool) -> toml::Value {
    if integer {
        toml::Value::Integer(x.round() as i64)
    } else {
        toml::Value::Float(x)
    }
}

/// A value of `range` at the unit coordinate `u` ∈ [0, 1).
fn at_unit(range: &AxisRange, u: f64) -> toml::Value {
    match range {
        AxisRange::Values(v) => {
            let k = ((u * v.len() as f64) as usize).min(v.len() - 1);
            v[k].clone()
        }
        AxisRange::Range {
            min, max, integer, ..
        } => {
            if *integer {
                // Each integer in [min, max] gets an equal share of [0, 1).
                let n = (max - min).round() as i64 + 1;
                let k = ((u * n as f64) as i64).min(n - 1);
                toml::Value::Integer(min.round() as i64 + k)
            } else {
                toml::Value::Float(min + (max - min) * u)
            }
        }
    }
}

type Point = Vec<(String, toml::Value)>;

fn points(study: &Study) -> Vec<Point> {
    let axes = &study.axes;
    if axes.is_empty() {
        return vec![Vec::new()];
    }
    match study.method {
        Method::Grid => {
            let lists: Vec<Vec<toml::Value>> = axes.iter().map(|a| grid_values(&a.range)).collect();
            let total: usize = lists.iter().map(Vec::len).product();
            (0..total)
                .map(|mut k| {
                    let mut p = Vec::with_capacity(axes.len());
                    for (a, list) in axes.iter().zip(&lists).rev() {
                        p.push((a.key.clone(), list[k % list.len()].clone()));
                        k /= list.len();
                    }
                    p.reverse();
                    p
                })
                .collect()
        }
        Method::Random => {
            let mut rng = StdRng::seed_from_u64(study.seed ^ 0x5A3D_1E00);
            (0..study.samples)
                .map(|_| {
                    axes.iter()
                        .map(|a| (a.key.clone(), at_unit(&a.range, rng.random_range(0.0..1.0))))
                        .collect()
                })
                .collect()
        }
        Method::LatinHypercube => {
            let n = study.samples;
            let mut rng = StdRng::seed_from_u64(study.seed ^ 0x1A71_4C0B);
            let strata: Vec<Vec<usize>> = axes
                .iter()
                .map(|_| {
                    let mut perm: Vec<usize> = (0..n).collect();
                    perm.shuffle(&mut rng);
                    perm
                })
                .collect();
            (0..n)
                .map(|i| {
                    axes.iter()
                        .zip(&strata)
                        .map(|(a, perm)| {
                            let u = (perm[i] as f64 + rng.random_range(0.0..1.0)) / n as f64;
                            (a.key.clone(), at_unit(&a.range, u))
                        })
                        .collect()
                })
                .collect()
        }
    }
}
