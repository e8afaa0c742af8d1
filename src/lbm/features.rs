//! The parts of the LBM model a scene switches on, and the stream-collide kernel that
//! follows from them (FluidX3D's feature switches): a part that is off costs nothing,
//! because the kernel that runs was built without it.

use crate::config::BoundaryKind;

use super::params::LbmParams;

/// The switched-on parts of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Features {
    /// Mass-tracking free surface (`solvers.free_surface`).
    pub free_surface: bool,
    /// A relaxation time per node from the rheology (else one constant tau).
    pub rheology: bool,
    /// A body force (Guo's forcing, `solvers.body_forces` with a non-zero `run.gravity`).
    pub body_force: bool,
    /// Obstacles (solid nodes, momentum exchange).
    pub obstacles: bool,
    /// Slip faces with a non-zero `lbm.slip_coefficient` (a slip face with 0 is a wall).
    pub slip_faces: bool,
    /// The regularised collision (`lbm.collision = "regularized"`).
    pub regularized: bool,
}

/// The stream-collide kernel a scene runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Constant tau, BGK, full of fluid, periodic and wall faces: one population copy
    /// (AA pattern), populations only ([`super::cpu::stream_collide_plain`]); with or
    /// without the body force.
    Plain {
        /// Guo's forcing on.
        forced: bool,
    },
    /// Everything else: the general pass with two population copies
    /// ([`super::cpu::stream_collide`]).
    General,
}

impl Features {
    /// The parts `p` switches on.
    pub fn of(p: &LbmParams) -> Self {
        Self {
            free_surface: p.free_surface,
            rheology: !p.rheology.is_constant(),
            body_force: p.gravity != [0.0; 3],
            obstacles: p.obstacles,
            slip_faces: p.slip_coefficient > 0.0 && p.boundaries.contains(&BoundaryKind::Slip),
            regularized: p.regularized,
        }
    }

    /// The kernel that runs these parts and nothing else.
    pub fn kernel(&self) -> Kernel {
        if self.free_surface || self.rheology || self.obstacles || self.slip_faces || self.regularized {
            Kernel::General
        } else {
            Kernel::Plain { forced: self.body_force }
        }
    }

    /// The names of the switched-on parts, for `check` and the summary.
    pub fn names(&self) -> Vec<&'static str> {
        let all = [
            (self.free_surface, "free surface"),
            (self.rheology, "rheology per node"),
            (self.body_force, "body force"),
            (self.obstacles, "obstacles"),
            (self.slip_faces, "slip faces"),
            (self.regularized, "regularised collision"),
        ];
        all.iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect()
    }
}

impl Kernel {
    /// GPU memory per node [bytes]: one f32 copy of the 19 populations (plain), or two
    /// copies with the types, marks, node state and, with `obstacles`, the link forces
    /// (general, [`super::gpu::general_bytes_per_node`]).
    pub fn gpu_bytes_per_node(&self, obstacles: bool) -> u64 {
        match self {
            Kernel::Plain { .. } => super::gpu::plain::PLAIN_BYTES_PER_NODE,
            Kernel::General => super::gpu::general_bytes_per_node(obstacles),
        }
    }

    /// Host memory of the CPU path per node [bytes]: one f64 copy of the populations, the
    /// types and the fill (plain), or two copies with both type arrays, the node state,
    /// fill, link forces, marks and the active list (general).
    pub fn host_bytes_per_node(&self) -> u64 {
        use super::state::{CellState, Surface};
        let q = super::lattice::Q as u64;
        let state = (std::mem::size_of::<CellState>() + std::mem::size_of::<Surface>()) as u64;
        match self {
            Kernel::Plain { .. } => q * 8 + 4 + std::mem::size_of::<Surface>() as u64,
            Kernel::General => 2 * q * 8 + 2 * 4 + state + 6 * 8 + 4 + 4,
        }
    }

    /// A one-line description for `check` and the run header.
    pub fn describe(&self) -> String {
        match self {
            Kernel::Plain { forced } => format!(
                "stream_collide_plain (BGK, constant tau, one population copy in the AA pattern{})",
                if *forced { ", Guo forcing" } else { "" }
            ),
            Kernel::General => "stream_collide (general: per-node tau, free surface, obstacles, slip; two population copies)".into(),
        }
    }
}
