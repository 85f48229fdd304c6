//! The bonded-particle DEM engine ("Hertz-Mindlin with Bonding", as in EDEM)
//! and the uniaxial compression test of Ke et al. (2026).
//!
//! One concept per file; each file's docs state the equations and sources:
//!
//! - [`material`]: materials, effective moduli, Table 1-2 defaults;
//! - `contact_sphere_sphere`: Hertz-Mindlin with Tsuji/EDEM damping,
//!   Coulomb limit, EDEM rolling friction;
//! - `contact_sphere_wall`: the same law against moving planes;
//! - [`bond`]: the Potyondy-Cundall parallel bond (paper Eq. 6-8,
//!   corrected), with EDEM's or LAMMPS's break rule; [`bond_bpm`]: LAMMPS
//!   `bpm/rotational`'s total-deformation law for the peer preset;
//!   `bond_lanes`: the blocks of eight bonds, sphere data and output sinks
//!   that both laws' passes share;
//! - `integrator`: velocity Verlet, deterministic reduction, divergence
//!   checks, energy account;
//! - [`timestep`]: Rayleigh and bond critical times;
//! - [`packing`], [`pellet`]: FCC and random packings of a cylinder, bonds
//!   at formation, density so the bulk density is 1000 kg/m^3;
//! - [`lammps_io`]: read/write LAMMPS data files to share structures with
//!   the peer;
//! - [`compression`]: the compression test, its config, curve and summary;
//! - [`vtk`]: ParaView output.
//!
//! The engine holds physics only. Studies that run it many times (the
//! convergence study, the throughput bench), the LAMMPS peer's driver and
//! the figures of a run live above it, in [`crate::study`].
//!
//! The library entry point:
//!
//! ```no_run
//! use fertibond::dem::{CompressionConfig, CompressionTest};
//! let cfg = CompressionConfig::paper(3.36e10, 2.24e10, 2.0e7, 3.6e6, 0.30);
//! let r = CompressionTest::new(cfg)?.run(&mut ())?;
//! println!("Y2 = {} N at Y1 = {} mm", r.peak_load_n, r.displacement_at_peak_mm);
//! # Ok::<(), fertibond::dem::DemError>(())
//! ```

pub mod bond;
pub mod bond_bpm;
mod bond_lanes;
pub mod cohesion;
pub mod compression;
mod contact_sphere_sphere;
mod contact_sphere_wall;
mod edem_preset;
mod error;
mod integrator;
pub mod lammps_io;
pub mod material;
mod neighbor;
pub mod packing;
mod particles;
pub mod pellet;
pub mod swelling;
pub mod timestep;
mod vec3;
pub mod vtk;

pub use bond::{
    Bond, BondKinematics, BondLaw, BondParams, BreakCriterion, FailureCounts, FailureMode,
};
pub use compression::{
    CompressionConfig, CompressionResult, CompressionTest, CurveRow, PeerStructure, Progress,
    StopReason,
};
pub use contact_sphere_sphere::{
    ContactForce, HertzMindlin, LeverArms, RollingModel, TangentialDamping,
};
pub use contact_sphere_wall::Wall;
pub use edem_preset::EDEM_PLATE_GAP_MM;
pub use error::DemError;
pub use integrator::{EnergyAccount, EngineParams, System, HEALTH_INTERVAL};
pub use material::{InteractionCoefficients, Material};
pub use particles::Particles;
pub use pellet::{Orientation, Packing, Pellet, PelletConfig, PelletStats};
pub use vec3::V3;
