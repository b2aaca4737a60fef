//! Checkpoints: the whole state of a run in a versioned binary file, from
//! which [`crate::SimulationBuilder::resume`] continues bit for bit.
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
//! [`crate::Simulation::state_digest`].
//!
//! Nothing else is needed because the neighbour lists are kept in a
//! canonical order ([`crate::neighbours`]), so the lists rebuilt on resume
//! give the same sums, and because the runs have no random draws after the
//! scene is built (flaws are dealt into the particles' rheology state,
//! which is stored).
//!
//! Files are written with [`crate::snapshot::write_atomic`]: a run killed
//! while writing leaves the previous checkpoint intact. A file that was cut
//! short or altered fails its checksum and is rejected with
//! [`SpedError::Checkpoint`].

use crate::diagnostics::{Conserved, StageTimes};
use crate::error::SpedError;
use crate::particles::Particles;
use sped_integrators::StepLimit;
use sped_math::SymTensor;
use sped_math::bytes::{DecodeError, Decoder, Encoder, fnv1a};
use sped_rheology::RheologyState;
use std::path::Path;

/// When [`crate::Simulation::checkpoint_every`] writes a checkpoint (and
/// always at the end of each run).
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CheckpointEvery {
    /// Every `n` steps.
    Steps(u64),
    /// Every `dt` of simulated time (the first step that crosses each multiple).
    SimulatedTime(f64),
    /// After at least this many wall-clock seconds since the last one (for
    /// queue limits on shared machines).
    WallSeconds(f64),
}

/// The checkpoint policy a simulation carries.
#[derive(Clone, Debug)]
pub(crate) struct Checkpointing {
    pub path: std::path::PathBuf,
    pub every: CheckpointEvery,
    pub user_data: Vec<u8>,
    pub last_wall: std::time::Instant,
}

impl Checkpointing {
    pub(crate) fn due(&self, step: u64, t0: f64, t1: f64) -> bool {
        match self.every {
            CheckpointEvery::Steps(n) => n > 0 && step % n == 0,
            CheckpointEvery::SimulatedTime(dt) => dt > 0.0 && (t1 / dt).floor() > (t0 / dt).floor(),
            CheckpointEvery::WallSeconds(s) => self.last_wall.elapsed().as_secs_f64() >= s,
        }
    }
}

/// File signature.
pub const MAGIC: &[u8; 8] = b"SPEDCKPT";
/// Format version written by this build.
pub const VERSION: u32 = 4;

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
    pub(crate) state: Vec<u8>,
    pub(crate) wall_seconds: f64,
    pub(crate) stage_times: StageTimes,
    pub(crate) neighbour_rebuilds: u64,
    user: Vec<u8>,
    /// The file it was read from (`<memory>` for [`Checkpoint::from_bytes`]),
    /// named by the errors of a resume that does not fit it.
    pub(crate) source: String,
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
    /// [`crate::Simulation::state_digest`]).
    pub fn state_digest(&self) -> u64 {
        fnv1a(&self.state)
    }
}

/// Assemble a checkpoint file from its parts.
pub(crate) fn assemble(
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

pub(crate) fn encode_sym(out: &mut Encoder, s: &SymTensor) {
    for v in s.to_array() {
        out.f64(v);
    }
}

pub(crate) fn decode_sym(d: &mut Decoder<'_>) -> Result<SymTensor, DecodeError> {
    Ok(SymTensor { xx: d.f64()?, yy: d.f64()?, zz: d.f64()?, xy: d.f64()?, xz: d.f64()?, yz: d.f64()? })
}

pub(crate) fn encode_step_limit(out: &mut Encoder, l: StepLimit) {
    out.f64(l.value);
    out.u64(l.particle as u64);
}

pub(crate) fn decode_step_limit(d: &mut Decoder<'_>) -> Result<StepLimit, DecodeError> {
    let value = d.f64()?;
    let particle = d.u64()?;
    Ok(StepLimit { value, particle: usize::try_from(particle).unwrap_or(usize::MAX) })
}

pub(crate) fn encode_conserved(out: &mut Encoder, c: &Conserved) {
    out.f64(c.mass);
    out.vec3(c.momentum);
    out.vec3(c.angular_momentum);
    for v in [c.kinetic_energy, c.internal_energy, c.potential_energy, c.momentum_scale, c.angular_momentum_scale] {
        out.f64(v);
    }
}

pub(crate) fn decode_conserved(d: &mut Decoder<'_>) -> Result<Conserved, DecodeError> {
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

/// Every field of the store, field by field.
pub(crate) fn decode_particles<S: RheologyState>(d: &mut Decoder<'_>, n: usize) -> Result<Particles<S>, DecodeError> {
    // Refuse before allocating if the block cannot hold n particles.
    if d.remaining() / 200 < n {
        return Err(d.error(format!("{} bytes cannot hold {n} particles", d.remaining())));
    }
    Particles::decode(d, n)
}
