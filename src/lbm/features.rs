//! The parts of the LBM model a scene switches on, and the stream-collide kernel that
//! follows from them (FluidX3D's feature switches): a part that is off costs nothing,
//! because the kernel that runs was built without it.

use crate::config::{BoundaryKind, PopulationStorage};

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
    /// The GPU stores the populations as f16 pairs (`lbm.population_storage = "f16"`,
    /// [`super::storage`]): a number format, not a part of the model, but only the
    /// general pass has it.
    pub f16_storage: bool,
}

/// The parts of the model a variant of the general stream-collide pass is compiled with
/// (`S::FREE_SURFACE` and so on are constants: a part that is off is not in its code).
/// [`Variant`] implements it for every combination; [`with_switches!`] calls the one that
/// matches a scene's [`Features`]. Slip faces are a branch on the links that leave through
/// a face, so they need no switch of their own.
pub trait Switches {
    /// Gas, interface cells and mass exchange ([`Features::free_surface`]).
    const FREE_SURFACE: bool;
    /// Per-node tau from the rheology ([`Features::rheology`]).
    const RHEOLOGY: bool;
    /// Guo's forcing ([`Features::body_force`]).
    const BODY_FORCE: bool;
    /// Obstacle nodes ([`Features::obstacles`]).
    const OBSTACLES: bool;
    /// The regularised collision ([`Features::regularized`]).
    const REGULARIZED: bool;
}

/// The variant with the parts `FS` (free surface), `RH` (rheology), `BF` (body force), `OB`
/// (obstacles) and `RG` (regularised collision) compiled in.
#[derive(Debug, Clone, Copy)]
pub struct Variant<const FS: bool, const RH: bool, const BF: bool, const OB: bool, const RG: bool>;

impl<const FS: bool, const RH: bool, const BF: bool, const OB: bool, const RG: bool> Switches for Variant<FS, RH, BF, OB, RG> {
    const FREE_SURFACE: bool = FS;
    const RHEOLOGY: bool = RH;
    const BODY_FORCE: bool = BF;
    const OBSTACLES: bool = OB;
    const REGULARIZED: bool = RG;
}

/// Every part compiled in, each taken or not at run time from the parameters: the
/// reference that every variant equals on the scenes it is built for (`stream_collide_node`).
pub type AllParts = Variant<true, true, true, true, true>;

/// `with_switches!(features, function, args...)` calls `function::<Variant<..>>(args...)`
/// with the [`Variant`] of the switched-on parts of `features` ([`Features`]).
#[macro_export]
macro_rules! with_switches {
    ($f:expr, $call:ident, $($arg:expr),* $(,)?) => {{
        let f: $crate::lbm::features::Features = $f;
        $crate::with_switches!(@pick [f.free_surface, f.rheology, f.body_force, f.obstacles, f.regularized] [] $call ($($arg),*))
    }};
    (@pick [$b:expr $(, $rest:expr)*] [$($done:tt)*] $call:ident $args:tt) => {
        if $b {
            $crate::with_switches!(@pick [$($rest),*] [$($done)* true,] $call $args)
        } else {
            $crate::with_switches!(@pick [$($rest),*] [$($done)* false,] $call $args)
        }
    };
    (@pick [] [$($done:tt)*] $call:ident ($($arg:expr),*)) => {
        $call::<$crate::lbm::features::Variant<$($done)*>>($($arg),*)
    };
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
    /// Everything else, and every scene with f16 storage: the general pass
    /// ([`super::cpu::stream_collide`]), on the GPU with one population copy in the AA
    /// pattern where it can (`shaders/lbm/populations_one.wgsl`), else two.
    General {
        /// How the GPU stores the populations ([`super::storage`]).
        storage: PopulationStorage,
        /// The GPU keeps one copy of the populations: f32 storage without slip faces (the
        /// partial slip reads a population that the cell beside rewrites in the same pass,
        /// and an f16 word holds two populations that two cells write).
        one_copy: bool,
    },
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
            f16_storage: p.population_storage == crate::config::PopulationStorage::F16,
        }
    }

    /// The kernel that runs these parts and nothing else.
    pub fn kernel(&self) -> Kernel {
        if self.free_surface || self.rheology || self.obstacles || self.slip_faces || self.regularized || self.f16_storage {
            Kernel::General {
                storage: if self.f16_storage { PopulationStorage::F16 } else { PopulationStorage::F32 },
                one_copy: !self.f16_storage && !self.slip_faces,
            }
        } else {
            Kernel::Plain { forced: self.body_force }
        }
    }

    /// The `override` constants of `shaders/lbm/stream_collide.wgsl` for these parts (the
    /// GPU's [`Switches`]): the pipeline is compiled with the parts that are on.
    pub fn pipeline_constants(&self) -> [(&'static str, f64); 5] {
        let b = |on: bool| if on { 1.0 } else { 0.0 };
        [
            ("FREE_SURFACE", b(self.free_surface)),
            ("RHEOLOGY", b(self.rheology)),
            ("BODY_FORCE", b(self.body_force)),
            ("OBSTACLES", b(self.obstacles)),
            ("REGULARIZED", b(self.regularized)),
        ]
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
    /// GPU memory per node [bytes]: one f32 copy of the 19 populations (plain), or one or
    /// two copies with the types, marks, node state and, with `obstacles`, the link forces
    /// (general, [`super::gpu::general_bytes_per_node`]).
    pub fn gpu_bytes_per_node(&self, obstacles: bool) -> u64 {
        match self {
            Kernel::Plain { .. } => super::gpu::plain::PLAIN_BYTES_PER_NODE,
            Kernel::General { storage, one_copy } => super::gpu::general_bytes_per_node(obstacles, *storage, *one_copy),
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
            Kernel::General { .. } => 2 * q * 8 + 2 * 4 + state + 6 * 8 + 4 + 4,
        }
    }

    /// A one-line description for `check` and the run header.
    pub fn describe(&self) -> String {
        match self {
            Kernel::Plain { forced } => format!(
                "stream_collide_plain (BGK, constant tau, one population copy in the AA pattern{})",
                if *forced { ", Guo forcing" } else { "" }
            ),
            Kernel::General { storage, one_copy } => format!(
                "stream_collide (general, {}; a variant compiled with the switched-on parts only)",
                match (storage, one_copy) {
                    (PopulationStorage::F16, _) => "two population copies, of f16 pairs on the GPU",
                    (_, true) => "two population copies on the CPU, one in the AA pattern on the GPU",
                    (_, false) => "two population copies (slip faces)",
                }
            ),
        }
    }
}
