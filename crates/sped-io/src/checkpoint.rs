//! Checkpoints: the whole state of a run in a versioned binary file, from
//! which `sped_core::SimulationBuilder::resume` continues bit for bit.
//!
//! # Format (version 2, little-endian)
//! ```text
//! b"SPEDCKPT"  u32 version  u64 payload length  payload  u64 FNV-1a(payload)
//! ```
//! The payload is a header (dimension, the stable names of kernel, equation of
//! state, rheology, gravity, integrator and neighbour search, a fingerprint
//! of the materials and the SPH options, particle and material counts, time
//! and step), then the state (see below) as one length-prefixed block, the
//! timing counters, and an opaque user block (a scene file, a sweep case).
//!
//! The state block holds every particle field in store order (the order the
//! solver sorted them into, so the resumed run needs no re-sort), the
//! derivatives of the last evaluation, the step limits, the time-step
//! controller with its memory, the conserved totals at the start (for the
//! energy guard and error reports), the last step and its criterion, and
//! the gravity and integrator models' carried state. Its hash is
//! `sped_core::Simulation::state_digest`.
//!
//! Nothing else is needed because the neighbour lists are kept in a
//! canonical order ([`sped_sph::neighbours`]), so the lists rebuilt on resume
//! give the same sums, and because the runs have no random draws after the
//! scene is built (flaws are dealt into the particles' rheology state,
//! which is stored).
//!
//! Files are written with [`crate::snapshot::write_atomic`]: a run killed
//! while writing leaves the previous checkpoint intact. A file that was cut
//! short or altered fails its checksum and is rejected with
//! [`SpedError::Checkpoint`].

use sped_eos::EquationOfState;
use sped_gravity::Gravity;
use sped_integrators::Integrator;
use sped_kernels::Kernel;
use sped_math::Dimension;
use sped_math::bytes::{DecodeError, Decoder, Encoder, fnv1a};
use sped_rheology::Rheology;
use sped_sph::config::SphConfig;
use sped_sph::diagnostics::{Conserved, StageTimes};
use sped_sph::error::SpedError;
use sped_sph::material::Material;
use sped_sph::neighbours::NeighbourSearch;
use sped_sph::scheme::Scheme;
use std::path::Path;

/// File signature.
pub const MAGIC: &[u8; 8] = b"SPEDCKPT";
/// Format version written by this build.
pub const VERSION: u32 = 5;

/// What a checkpoint says about the run that wrote it.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CheckpointHeader {
    /// Spatial dimension.
    pub dimension: u32,
    /// Kernel name.
    pub kernel: String,
    /// Equation-of-state type.
    pub eos: String,
    /// Rheology type.
    pub rheology: String,
    /// Gravity model name.
    pub gravity: String,
    /// Integrator name.
    pub integrator: String,
    /// Neighbour search name.
    pub search: String,
    /// Hash of the materials and SPH options (their `Debug` form, which
    /// prints every `f64` exactly).
    pub fingerprint: u64,
    /// Number of particles.
    pub particles: usize,
    /// Number of materials.
    pub materials: usize,
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
}

/// A checkpoint read back (checksum verified), ready to resume from.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The header.
    pub header: CheckpointHeader,
    /// The run's state (read by sped-core's resume).
    #[doc(hidden)]
    pub state: Vec<u8>,
    /// The run's wall seconds (read by sped-core's resume).
    #[doc(hidden)]
    pub wall_seconds: f64,
    /// The run's stage times (read by sped-core's resume).
    #[doc(hidden)]
    pub stage_times: StageTimes,
    /// The run's neighbour rebuilds (read by sped-core's resume).
    #[doc(hidden)]
    pub neighbour_rebuilds: u64,
    user: Vec<u8>,
    /// The file it was read from (`<memory>` for [`Checkpoint::from_bytes`]),
    /// named by the errors of a resume that does not fit it.
    // Set by Checkpoint::read.
    source: String,
}

impl Checkpoint {
    /// Read and verify a checkpoint file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, SpedError> {
        let path = path.as_ref();
        let bytes =
            std::fs::read(path).map_err(|source| SpedError::Read { path: path.display().to_string(), source })?;
        let mut ck = Self::from_bytes(&bytes).map_err(|e| match e {
            SpedError::Checkpoint { message, .. } => {
                SpedError::Checkpoint { path: path.display().to_string(), message }
            }
            other => other,
        })?;
        ck.source = path.display().to_string();
        Ok(ck)
    }

    /// Verify and decode a checkpoint held in memory.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, SpedError> {
        let bad = |message: String| SpedError::Checkpoint { path: "<memory>".into(), message };
        if bytes.len() < 28 || &bytes[..8] != MAGIC {
            return Err(bad("not a sped checkpoint (no SPEDCKPT signature)".into()));
        }
        let mut d = Decoder::new(&bytes[8..]);
        let version = d.u32().map_err(|e| bad(e.to_string()))?;
        if version != VERSION {
            return Err(bad(format!("format version {version}; this build reads version {VERSION}")));
        }
        let len = d.u64().map_err(|e| bad(e.to_string()))?;
        let start = 20usize;
        if (bytes.len() as u64) < start as u64 + len + 8 {
            return Err(bad(format!(
                "truncated: the payload should be {len} bytes, the file has {} after the header",
                bytes.len().saturating_sub(start)
            )));
        }
        let end = start + len as usize;
        let payload = &bytes[start..end];
        let mut sum = [0u8; 8];
        sum.copy_from_slice(&bytes[end..end + 8]);
        if u64::from_le_bytes(sum) != fnv1a(payload) {
            return Err(bad("checksum mismatch: the file is damaged or was cut short".into()));
        }
        Self::decode_payload(payload).map_err(|e| bad(e.to_string()))
    }

    fn decode_payload(payload: &[u8]) -> Result<Self, DecodeError> {
        let mut d = Decoder::new(payload);
        let header = CheckpointHeader {
            dimension: d.u32()?,
            kernel: d.str()?.to_string(),
            eos: d.str()?.to_string(),
            rheology: d.str()?.to_string(),
            gravity: d.str()?.to_string(),
            integrator: d.str()?.to_string(),
            search: d.str()?.to_string(),
            fingerprint: d.u64()?,
            particles: d.len(u32::MAX as usize)?,
            materials: d.len(u32::MAX as usize)?,
            time: d.f64()?,
            step: d.u64()?,
        };
        let state = d.blob()?.to_vec();
        let wall_seconds = d.f64()?;
        let stage_times =
            StageTimes { neighbours: d.f64()?, pass1: d.f64()?, pass2: d.f64()?, gravity: d.f64()?, checks: d.f64()? };
        let neighbour_rebuilds = d.u64()?;
        let user = d.blob()?.to_vec();
        if d.remaining() != 0 {
            return Err(d.error("trailing bytes"));
        }
        Ok(Self { header, state, wall_seconds, stage_times, neighbour_rebuilds, user, source: "<memory>".into() })
    }

    /// The file the checkpoint was read from (`<memory>` when it came from
    /// [`Checkpoint::from_bytes`]).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The user block stored with the checkpoint (empty if none).
    pub fn user_data(&self) -> &[u8] {
        &self.user
    }

    /// The hash of the state block (equal to the writer's
    /// `sped_core::Simulation::state_digest`).
    pub fn state_digest(&self) -> u64 {
        fnv1a(&self.state)
    }
}

/// The header a simulation of the scheme `S` and these parameters writes,
/// `at` its number of particles, time and step.
// Used by sped-core's checkpoint writer and resume.
#[doc(hidden)]
pub fn header_of<S: Scheme>(
    materials: &[Material<S::Eos, S::Rheology>],
    config: &SphConfig,
    terms: &str,
    gravity: &S::Gravity,
    integrator: &S::Integrator,
    at: (usize, f64, u64),
) -> CheckpointHeader {
    let (particles, time, step) = at;
    CheckpointHeader {
        dimension: S::Dim::DIM as u32,
        kernel: S::Kernel::NAME.to_string(),
        eos: S::Eos::NAME.to_string(),
        rheology: S::Rheology::stable_name(),
        gravity: gravity.name().to_string(),
        integrator: integrator.name().to_string(),
        search: S::Search::NAME.to_string(),
        fingerprint: sped_math::bytes::fnv1a(format!("{materials:?}{config:?}{terms}").as_bytes()),
        particles,
        materials: materials.len(),
        time,
        step,
    }
}

/// Assemble a checkpoint file from its parts.
// Used by sped-core's checkpoint writer.
#[doc(hidden)]
pub fn assemble(
    header: &CheckpointHeader,
    state: &[u8],
    wall_seconds: f64,
    times: &StageTimes,
    neighbour_rebuilds: u64,
    user: &[u8],
) -> Vec<u8> {
    let mut p = Encoder::new();
    p.u32(header.dimension);
    for s in [&header.kernel, &header.eos, &header.rheology, &header.gravity, &header.integrator, &header.search] {
        p.str(s);
    }
    p.u64(header.fingerprint);
    p.u64(header.particles as u64);
    p.u64(header.materials as u64);
    p.f64(header.time);
    p.u64(header.step);
    p.blob(state);
    p.f64(wall_seconds);
    for v in [times.neighbours, times.pass1, times.pass2, times.gravity, times.checks] {
        p.f64(v);
    }
    p.u64(neighbour_rebuilds);
    p.blob(user);
    let payload = p.into_bytes();
    let mut out = Vec::with_capacity(payload.len() + 28);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
    out
}

// Used by sped-core's checkpoint writer.
#[doc(hidden)]
pub fn encode_conserved(out: &mut Encoder, c: &Conserved) {
    out.f64(c.mass);
    out.vec3(c.momentum);
    out.vec3(c.angular_momentum);
    for v in [c.kinetic_energy, c.internal_energy, c.potential_energy, c.momentum_scale, c.angular_momentum_scale] {
        out.f64(v);
    }
}

// Used by sped-core's resume.
#[doc(hidden)]
pub fn decode_conserved(d: &mut Decoder<'_>) -> Result<Conserved, DecodeError> {
    Ok(Conserved {
        mass: d.f64()?,
        momentum: d.vec3()?,
        angular_momentum: d.vec3()?,
        kinetic_energy: d.f64()?,
        internal_energy: d.f64()?,
        potential_energy: d.f64()?,
        momentum_scale: d.f64()?,
        angular_momentum_scale: d.f64()?,
    })
}
