//! The loads accumulator: every component adds its body force, its moment about the CG and its
//! generalized forces; the equations of motion only sum them (docs/physics.md, *Loads*).
//!
//! A force F applied at the deformed point r with translation shapes phi_k adds F to the body
//! force, r x F to the moment about the CG and phi_k . F to the generalized force of mode k
//! (virtual work). Sources are kept apart (aerodynamics, thrust, each registered component) for
//! the `/loads` log topic; the totals are summed in source order.

use nalgebra::Vector3;

/// Force and moment of one source, body axes, moment about the CG.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SourceLoads {
    /// Force (N).
    pub force: Vector3<f64>,
    /// Moment about the CG (N m).
    pub moment: Vector3<f64>,
}

impl SourceLoads {
    /// Add a force `f` applied at `r` (moment r x f).
    #[inline]
    pub fn add_force_at(&mut self, r: &Vector3<f64>, f: &Vector3<f64>) {
        self.force += f;
        self.moment += r.cross(f);
    }
}

/// The loads of one evaluation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Loads {
    /// Per source: [`Loads::AERO`], [`Loads::THRUST`], then registered components in order.
    pub sources: Vec<SourceLoads>,
    /// Generalized force of every kept mode (N per unit eta), all sources together.
    pub q: Vec<f64>,
}

impl Loads {
    /// Source index of the aerodynamic loads.
    pub const AERO: usize = 0;
    /// Source index of the engine thrust.
    pub const THRUST: usize = 1;

    /// Zero loads of `sources` sources over `modes` kept modes.
    pub fn new(sources: usize, modes: usize) -> Self {
        Self {
            sources: vec![SourceLoads::default(); sources.max(2)],
            q: vec![0.0; modes],
        }
    }

    /// Zero everything.
    #[inline]
    pub fn clear(&mut self) {
        for s in self.sources.iter_mut() {
            *s = SourceLoads::default();
        }
        self.q.fill(0.0);
    }

    /// Add a force `f` of source `source` applied at the deformed point `r` with translation
    /// shapes `phi` (one per kept mode): F, r x F and phi_k . F (module docs).
    #[inline]
    pub fn add_point_force(
        &mut self,
        source: usize,
        r: &Vector3<f64>,
        phi: &[Vector3<f64>],
        f: &Vector3<f64>,
    ) {
        self.sources[source].add_force_at(r, f);
        for (q, p) in self.q.iter_mut().zip(phi) {
            *q += p.dot(f);
        }
    }

    /// Total force (source order).
    #[inline]
    pub fn total_force(&self) -> Vector3<f64> {
        let mut f = self.sources[0].force;
        for s in &self.sources[1..] {
            f += s.force;
        }
        f
    }

    /// Total moment about the CG (source order).
    #[inline]
    pub fn total_moment(&self) -> Vector3<f64> {
        let mut m = self.sources[0].moment;
        for s in &self.sources[1..] {
            m += s.moment;
        }
        m
    }
}
