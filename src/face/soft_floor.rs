//! A soft floor under the bases: each base sinks into a Winkler foundation by its contact
//! pressure (the **contact** part of a rapier step, through [`PhysicsHooks`]).
//!
//! Winkler foundation of modulus k [Pa/m]: the sinkage at a point of the footprint is the
//! pressure there over k, s = p/k. For a rigid base (footprint area A [m²], centroid (x̄, ȳ),
//! second moments I_y = ∫(x − x̄)² dA and I_x = ∫(y − ȳ)² dA [m⁴] about it, in the base's own
//! frame: x towards the coal, y along the face) carrying a normal load N [N] whose centre of
//! pressure is (x̄ + e_x, ȳ + e_y), the pressure is linear:
//!
//! p(x, y) = N/A + N·e_x·(x − x̄)/I_y + N·e_y·(y − ȳ)/I_x                            [Pa]
//!
//! so the base sinks by s̄ = N/(A·k) at its centroid and pitches by θ = N·e_x/(k·I_y) [rad].
//! For a rectangle L long, I_y = A·L²/12, and the toe pressure is N/A·(1 + 6·e_x/L).
//!
//! Each step, before rapier's narrow phase, [`SoftFloor::measure`] sums the normal impulses
//! of the last step's base–floor contacts into N and its moments about the footprint's
//! centroid (f = impulse/Δt), forms the sinkage field's target s̄, θ_x = ∂s/∂x, θ_y = ∂s/∂y,
//! and moves the field towards it with the floor's time constant τ:
//!
//! ds/dt = (s_target − s)/τ
//!
//! The hook ([`PhysicsHooks::modify_solver_contacts`]) then adds s(x, y) at each base–floor
//! solver contact's point to its separation `dist`, so the solver holds the base s deeper
//! than it would on a rigid floor. The resultant rather than each contact's own f_i/a_i
//! forms the field: rapier solves a base's footprint on its corner contacts, and four corner
//! springs of A/4 each would make the base's rotational stiffness k·A·L²/4, three times the
//! continuous foundation's k·A·L²/12.
//!
//! The lag τ is the floor's consolidation and what keeps the coupling stable: a sinkage set
//! from the last step's force alone feeds the base's inertia back into its own contact
//! force. The floor is elastic: a base that is unloaded (its legs lowered) rises out of its
//! imprint, and a base that moves takes its field with it (the imprint is not left in the
//! floor). A load beyond the footprint's kern (e_x > L/6 for a rectangle) would ask for a
//! negative sinkage at the heel: s is held at 0 there, where the heel rests on the floor's
//! surface (no lift-off is solved). A frozen support's bodies are fixed and its colliders out
//! of the pipeline: it keeps the pose and the field it had.

use rapier3d::prelude::*;
use std::collections::HashMap;

/// The floor's parameters (`[floor.soft]`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SoftFloorConfig {
    /// Winkler modulus k: the pressure per metre of sinkage [Pa/m]. 30–300 MPa/m is a
    /// mudstone or fireclay floor that 2–4 MPa of toe pressure sinks 7–130 mm; a competent
    /// sandstone floor is above 1 GPa/m.
    pub modulus_pa_per_m: f64,
    /// Time constant τ of the sinkage's response to the pressure [s].
    pub time_constant_s: f64,
}

/// The footprint of a base: the bottom faces of its lowest colliders, in the base's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Area A [m²].
    pub area_m2: f64,
    /// Centroid x̄, ȳ in the base's frame [m].
    pub centroid_m: [f64; 2],
    /// Second moment about the centroid along x (pitch), I_y = ∫(x − x̄)² dA [m⁴].
    pub i_pitch_m4: f64,
    /// Second moment about the centroid along y (roll), I_x = ∫(y − ȳ)² dA [m⁴].
    pub i_roll_m4: f64,
    /// The rectangle bounding it, x0, x1, y0, y1 [m].
    pub extent_m: [f64; 4],
}

impl Footprint {
    /// The footprint of axis-aligned rectangles [x0, x1] × [y0, y1] [m].
    pub fn of_rectangles(rects: &[[f64; 4]]) -> Self {
        let area = |r: &[f64; 4]| (r[1] - r[0]) * (r[3] - r[2]);
        let a: f64 = rects.iter().map(area).sum();
        let cx = rects
            .iter()
            .map(|r| area(r) * 0.5 * (r[0] + r[1]))
            .sum::<f64>()
            / a;
        let cy = rects
            .iter()
            .map(|r| area(r) * 0.5 * (r[2] + r[3]))
            .sum::<f64>()
            / a;
        // a rectangle's own moment plus the parallel-axis term
        let i = |lo: f64, hi: f64, c: f64, ar: f64| {
            ar * ((hi - lo).powi(2) / 12.0 + (0.5 * (lo + hi) - c).powi(2))
        };
        let bound = |k: usize, f: fn(f64, f64) -> f64, start: f64| {
            rects.iter().map(|r| r[k]).fold(start, f)
        };
        Self {
            area_m2: a,
            centroid_m: [cx, cy],
            i_pitch_m4: rects.iter().map(|r| i(r[0], r[1], cx, area(r))).sum(),
            i_roll_m4: rects.iter().map(|r| i(r[2], r[3], cy, area(r))).sum(),
            extent_m: [
                bound(0, f64::min, f64::INFINITY),
                bound(1, f64::max, f64::NEG_INFINITY),
                bound(2, f64::min, f64::INFINITY),
                bound(3, f64::max, f64::NEG_INFINITY),
            ],
        }
    }

    /// The footprint of a body's colliders: the x–y extent, in the body's frame, of those
    /// whose bottom (the lowest z of their bounding box) is within 1 mm of the lowest — the
    /// two pontoons of a shield's base. Exact for boxes not turned about x or y.
    pub fn of_body(colliders: &ColliderSet, handles: &[ColliderHandle]) -> Option<Self> {
        let boxes: Vec<_> = handles
            .iter()
            .filter_map(|h| colliders.get(*h))
            .map(|c| {
                let at = c.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
                c.shape().compute_aabb(&at)
            })
            .collect();
        let bottom = boxes.iter().map(|b| b.mins.z).fold(f32::INFINITY, f32::min);
        let rects: Vec<[f64; 4]> = boxes
            .iter()
            .filter(|b| b.mins.z <= bottom + 1e-3)
            .map(|b| [b.mins.x, b.maxs.x, b.mins.y, b.maxs.y].map(f64::from))
            .collect();
        (!rects.is_empty()).then(|| Self::of_rectangles(&rects))
    }
}

/// The sinkage field under one base, and the load last measured on it.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Sinkage {
    /// Sinkage at the footprint's centroid s̄ [m].
    pub centroid_m: f64,
    /// ∂s/∂x: the pitch the field gives the base, toe down positive [rad].
    pub pitch_rad: f64,
    /// ∂s/∂y [rad].
    pub roll_rad: f64,
    /// Normal load N last measured [N].
    pub load_n: f64,
    /// Its centre of pressure's offset from the centroid, e_x, e_y [m].
    pub eccentricity_m: [f64; 2],
}

impl Sinkage {
    /// The sinkage at (x, y) in the base's frame, the footprint's centroid at `c` [m]
    /// (never negative: see the module doc).
    fn at_m(&self, c: [f64; 2], x: f64, y: f64) -> f64 {
        (self.centroid_m + self.pitch_rad * (x - c[0]) + self.roll_rad * (y - c[1])).max(0.0)
    }

    /// The deepest sinkage over `footprint` (at a corner of its bounding rectangle) [m].
    pub fn deepest_m(&self, footprint: &Footprint) -> f64 {
        let [x0, x1, y0, y1] = footprint.extent_m;
        [(x0, y0), (x0, y1), (x1, y0), (x1, y1)]
            .iter()
            .map(|(x, y)| self.at_m(footprint.centroid_m, *x, *y))
            .fold(0.0, f64::max)
    }
}

/// What `metrics.json` records of one base on a soft floor (`soft_floor[]`), over the run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SinkageRecord {
    /// The support.
    pub support: usize,
    /// Sinkage at the footprint's centroid at the end [mm].
    pub sinkage_mm: f64,
    /// Pitch the floor gives the base at the end, toe down positive [mrad].
    pub pitch_mrad: f64,
    /// The deepest centroid sinkage [mm].
    pub peak_sinkage_mm: f64,
    /// The highest pressure k·s under the footprint (the toe pressure of a base loaded
    /// towards its toe) [MPa].
    pub peak_pressure_mpa: f64,
}

/// One base on the soft floor.
#[derive(Debug, Clone)]
struct SoftBase {
    body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
    footprint: Footprint,
    sinkage: Sinkage,
    /// The deepest centroid sinkage and the deepest sinkage anywhere so far [m].
    peak_m: [f64; 2],
}

/// The soft floor: its parameters, the floor's colliders and every base on it.
#[derive(Debug, Clone)]
pub struct SoftFloor {
    /// The floor's parameters.
    pub config: SoftFloorConfig,
    floor: Vec<ColliderHandle>,
    bases: Vec<SoftBase>,
    /// Base index of each base collider.
    base_of: HashMap<ColliderHandle, usize>,
}

impl SoftFloor {
    /// A soft floor of `floor`'s colliders with no base on it yet.
    pub fn new(config: SoftFloorConfig, floor: Vec<ColliderHandle>) -> Self {
        Self {
            config,
            floor,
            bases: Vec::new(),
            base_of: HashMap::new(),
        }
    }

    /// Put `body` (its `colliders` those that touch the floor) on the soft floor, its
    /// footprint taken from them; its contacts then go through the hook. Its index.
    pub fn add_base(
        &mut self,
        colliders: &mut ColliderSet,
        body: RigidBodyHandle,
        handles: &[ColliderHandle],
    ) -> Option<usize> {
        let footprint = Footprint::of_body(colliders, handles)?;
        let i = self.bases.len();
        for h in handles {
            if let Some(c) = colliders.get_mut(*h) {
                c.set_active_hooks(c.active_hooks() | ActiveHooks::MODIFY_SOLVER_CONTACTS);
            }
            self.base_of.insert(*h, i);
        }
        self.bases.push(SoftBase {
            body,
            colliders: handles.to_vec(),
            footprint,
            sinkage: Sinkage::default(),
            peak_m: [0.0; 2],
        });
        Some(i)
    }

    /// The footprint of base `i`.
    pub fn footprint(&self, i: usize) -> Footprint {
        self.bases[i].footprint
    }

    /// The sinkage field under base `i`.
    pub fn sinkage(&self, i: usize) -> Sinkage {
        self.bases[i].sinkage
    }

    /// Measure each base's load from the last step's contacts (a step `dt_s` long) and move
    /// its sinkage field towards N/(A·k) and its tilts (see the module doc). A base without
    /// loaded floor contacts (frozen, or its contacts new this step) keeps its field.
    pub fn measure(&mut self, world: &PhysicsWorld, dt_s: f64) {
        if dt_s <= 0.0 {
            return;
        }
        let k = self.config.modulus_pa_per_m;
        let gain = (dt_s / self.config.time_constant_s).min(1.0);
        for base in &mut self.bases {
            let Some(body) = world.bodies.get(base.body) else {
                continue;
            };
            if !body.is_dynamic() {
                continue;
            }
            let c = base.footprint.centroid_m;
            let (mut n, mut mx, mut my) = (0.0, 0.0, 0.0);
            for h in &base.colliders {
                let Some(co) = world.colliders.get(*h) else {
                    continue;
                };
                let at = co.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
                for pair in world.narrow_phase.contact_pairs_with(*h) {
                    let base_first = pair.collider1 == *h;
                    let other = if base_first {
                        pair.collider2
                    } else {
                        pair.collider1
                    };
                    if !self.floor.contains(&other) {
                        continue;
                    }
                    for m in pair.solver_manifolds() {
                        let sub = if base_first {
                            m.subshape_pos1()
                        } else {
                            m.subshape_pos2()
                        };
                        for pt in &m.points {
                            let f = f64::from(pt.data.impulse) / dt_s;
                            if f <= 0.0 {
                                continue;
                            }
                            let local = if base_first { pt.local_p1 } else { pt.local_p2 };
                            let local = sub.map_or(local, |s| s.transform_point(local));
                            let p = at.transform_point(local);
                            n += f;
                            mx += f * (f64::from(p.x) - c[0]);
                            my += f * (f64::from(p.y) - c[1]);
                        }
                    }
                }
            }
            if n <= 0.0 {
                continue;
            }
            let fp = base.footprint;
            let target = [
                n / (fp.area_m2 * k),
                mx / (fp.i_pitch_m4 * k),
                my / (fp.i_roll_m4 * k),
            ];
            let s = &mut base.sinkage;
            s.centroid_m += gain * (target[0] - s.centroid_m);
            s.pitch_rad += gain * (target[1] - s.pitch_rad);
            s.roll_rad += gain * (target[2] - s.roll_rad);
            s.load_n = n;
            s.eccentricity_m = [mx / n, my / n];
            let deepest = s.deepest_m(&fp);
            base.peak_m = [
                base.peak_m[0].max(s.centroid_m),
                base.peak_m[1].max(deepest),
            ];
        }
    }

    /// Base `i`'s record, `support` its support.
    pub fn record(&self, i: usize, support: usize) -> SinkageRecord {
        let b = &self.bases[i];
        SinkageRecord {
            support,
            sinkage_mm: b.sinkage.centroid_m * 1e3,
            pitch_mrad: b.sinkage.pitch_rad * 1e3,
            peak_sinkage_mm: b.peak_m[0] * 1e3,
            peak_pressure_mpa: b.peak_m[1] * self.config.modulus_pa_per_m / 1e6,
        }
    }
}

impl PhysicsHooks for SoftFloor {
    /// Each base–floor solver contact's separation grows by the base's sinkage at its point.
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let (base_first, i) = match (
            self.base_of.get(&ctx.collider1),
            self.base_of.get(&ctx.collider2),
        ) {
            (Some(i), None) if self.floor.contains(&ctx.collider2) => (true, *i),
            (None, Some(i)) if self.floor.contains(&ctx.collider1) => (false, *i),
            _ => return,
        };
        let base = &self.bases[i];
        let Some(body) = ctx.bodies.get(base.body) else {
            return;
        };
        let pose = *body.position();
        let (c, s) = (base.footprint.centroid_m, base.sinkage);
        let Some(m) = ctx.rigid_mut() else {
            return;
        };
        for sc in m.solver_contacts.iter_mut() {
            // inside the hook the anchors are world points
            let world_pt = if base_first { sc.anchor1 } else { sc.anchor2 };
            let p = pose.inverse_transform_point(world_pt);
            sc.dist += s.at_m(c, f64::from(p.x), f64::from(p.y)) as f32;
        }
    }
}
