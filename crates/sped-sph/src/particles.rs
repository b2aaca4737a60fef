//! The struct-of-arrays particle store.

use crate::error::SpedError;
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::{DVec3, SymTensor};
use sped_rheology::RheologyState;

/// How a particle moves.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ParticleKind {
    /// Moves under the forces.
    #[default]
    Free = 0,
    /// Moves with its prescribed, constant velocity (clamps, walls, pistons);
    /// its density, energy and stress still evolve, so it transmits stress.
    Boundary = 1,
}

/// The initial values of one particle.
#[derive(Copy, Clone, Debug)]
pub struct ParticleInit<S> {
    /// Position.
    pub position: DVec3,
    /// Velocity.
    pub velocity: DVec3,
    /// Mass.
    pub mass: f64,
    /// Density.
    pub density: f64,
    /// Specific internal energy.
    pub energy: f64,
    /// Deviatoric stress.
    pub deviatoric_stress: SymTensor,
    /// Smoothing length.
    pub smoothing_length: f64,
    /// Material index.
    pub material: u32,
    /// Free or boundary.
    pub kind: ParticleKind,
    /// Rheology state (damage, …).
    pub rheology_state: S,
}

impl<S: Default> ParticleInit<S> {
    /// A free particle at rest with zero stress and energy.
    pub fn new(position: DVec3, mass: f64, density: f64, smoothing_length: f64, material: u32) -> Self {
        Self {
            position,
            velocity: DVec3::ZERO,
            mass,
            density,
            energy: 0.0,
            deviatoric_stress: SymTensor::ZERO,
            smoothing_length,
            material,
            kind: ParticleKind::Free,
            rheology_state: S::default(),
        }
    }
}

/// How the integrators treat a field of the store.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Evolution {
    /// Moved with the velocity (and a term's drift correction): `x += v dt`.
    Drifted,
    /// Kicked with its rate: `y += ẏ dt` (saved before a step, so that the
    /// two-stage integrators restart from it).
    Kicked,
    /// Set once at the start.
    Constant,
    /// Recomputed by every evaluation from the others.
    Derived,
}

/// When a field carries information.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Presence {
    /// For every rheology.
    Always,
    /// Only for rheologies with deviatoric stress (zero otherwise, and not
    /// saved or kicked).
    WithStress,
}

/// What an initial value must be ([`Particles::validate`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Requirement {
    /// Finite and greater than zero.
    Positive,
    /// Finite.
    Finite,
    /// Anything (set by the store or by the first evaluation).
    Any,
}

/// One field of the store as the table in `particles.rs` declares it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct FieldInfo {
    /// The store's field (and the VTU array's name).
    pub name: &'static str,
    /// The name a snapshot's field selection uses (`sped_io::FieldSet`).
    pub snapshot: &'static str,
    /// The CSV columns, one per component (`x, y, z`; `vx, vy, vz`; `s_xx`,
    /// …); empty for a model state's field (one column, its name).
    pub columns: &'static [&'static str],
    /// SI unit (`1` for none).
    pub unit: &'static str,
    /// How the integrators treat it.
    pub evolution: Evolution,
    /// When it carries information.
    pub presence: Presence,
    /// What an initial value must be.
    pub requirement: Requirement,
    /// Whether the state digest (`sped_core::Simulation::state_hash`) covers it.
    pub hashed: bool,
}

/// What a field of the store holds per particle: its components, its
/// finiteness and its checkpoint encoding.
pub trait FieldValue: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// Number of components (1 for a scalar).
    const COMPONENTS: usize;
    /// True for counts, ids and kinds (snapshots write them as integers).
    const INTEGER: bool = false;
    /// Component `k` as a number.
    fn component(&self, k: usize) -> f64;
    /// True when every component is finite.
    fn is_finite(&self) -> bool;
    /// Append to a checkpoint.
    fn encode(&self, out: &mut Encoder);
    /// Read back what [`FieldValue::encode`] wrote.
    fn decode(d: &mut Decoder<'_>) -> Result<Self, DecodeError>;
    /// The field as vectors (for VTU vector arrays), if it is one.
    fn as_vectors(_values: &[Self]) -> Option<&[DVec3]> {
        None
    }
    /// The field as symmetric tensors (for VTU tensor arrays), if it is one.
    fn as_tensors(_values: &[Self]) -> Option<&[SymTensor]> {
        None
    }
}

impl FieldValue for f64 {
    const COMPONENTS: usize = 1;
    fn component(&self, _: usize) -> f64 {
        *self
    }
    fn is_finite(&self) -> bool {
        f64::is_finite(*self)
    }
    fn encode(&self, out: &mut Encoder) {
        out.f64(*self);
    }
    fn decode(d: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        d.f64()
    }
}

impl FieldValue for u32 {
    const COMPONENTS: usize = 1;
    const INTEGER: bool = true;
    fn component(&self, _: usize) -> f64 {
        *self as f64
    }
    fn is_finite(&self) -> bool {
        true
    }
    fn encode(&self, out: &mut Encoder) {
        out.u32(*self);
    }
    fn decode(d: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        d.u32()
    }
}

impl FieldValue for u64 {
    const COMPONENTS: usize = 1;
    const INTEGER: bool = true;
    fn component(&self, _: usize) -> f64 {
        *self as f64
    }
    fn is_finite(&self) -> bool {
        true
    }
    fn encode(&self, out: &mut Encoder) {
        out.u64(*self);
    }
    fn decode(d: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        d.u64()
    }
}

impl FieldValue for ParticleKind {
    const COMPONENTS: usize = 1;
    const INTEGER: bool = true;
    fn component(&self, _: usize) -> f64 {
        *self as u8 as f64
    }
    fn is_finite(&self) -> bool {
        true
    }
    fn encode(&self, out: &mut Encoder) {
        out.u8(*self as u8);
    }
    fn decode(d: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        match d.u8()? {
            0 => Ok(ParticleKind::Free),
            1 => Ok(ParticleKind::Boundary),
            k => Err(d.error(format!("particle kind {k}"))),
        }
    }
}

impl FieldValue for DVec3 {
    const COMPONENTS: usize = 3;
    fn component(&self, k: usize) -> f64 {
        self[k]
    }
    fn is_finite(&self) -> bool {
        DVec3::is_finite(*self)
    }
    fn encode(&self, out: &mut Encoder) {
        out.vec3(*self);
    }
    fn decode(d: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        d.vec3()
    }
    fn as_vectors(values: &[Self]) -> Option<&[DVec3]> {
        Some(values)
    }
}

impl FieldValue for SymTensor {
    const COMPONENTS: usize = 6;
    fn component(&self, k: usize) -> f64 {
        self.to_array()[k]
    }
    fn is_finite(&self) -> bool {
        SymTensor::is_finite(self)
    }
    fn encode(&self, out: &mut Encoder) {
        for v in self.to_array() {
            out.f64(v);
        }
    }
    fn decode(d: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(SymTensor { xx: d.f64()?, yy: d.f64()?, zz: d.f64()?, xy: d.f64()?, xz: d.f64()?, yz: d.f64()? })
    }
    fn as_tensors(values: &[Self]) -> Option<&[SymTensor]> {
        Some(values)
    }
}

/// The first non-finite component of a value (for the error that names it).
fn first_bad<T: FieldValue>(v: &T) -> f64 {
    (0..T::COMPONENTS).map(|k| v.component(k)).find(|c| !c.is_finite()).unwrap_or(f64::NAN)
}

/// The store, declared once: every field with its type, initial value
/// (from the [`ParticleInit`] `p` and the particle's number `id`), and its
/// [`FieldInfo`]. Everything that walks the fields (permutation,
/// validation, saving for the integrators, the finiteness check, the
/// checkpoint codec, the snapshot columns, the byte count, the state
/// digest) is generated from it, in its order; the rheology state follows
/// as its own column group ([`RheologyState::field_name`]).
macro_rules! particle_store {
    (
        ($p:ident, $id:ident)
        $(
            $(#[$doc:meta])*
            $name:ident: $ty:ty = $init:expr,
                $evolution:ident, $presence:ident, $requirement:ident, hashed: $hashed:literal,
                snapshot: $snapshot:literal, columns: $columns:expr, unit: $unit:literal;
        )*
    ) => {
        /// All particles, one array per field. Owned by the core; models see
        /// only the slices they need. Indices change when the store is
        /// [`Particles::permute`]d (the core sorts by material and then along
        /// a Z-order curve); [`Particles::id`] is the persistent identity.
        #[derive(Clone, Debug, Default)]
        pub struct Particles<S> {
            $( $(#[$doc])* pub $name: Vec<$ty>, )*
            /// Rheology state per particle (zero-sized for stateless models).
            pub rheology_state: Vec<S>,
        }

        /// The store's fields in order (without the rheology state's).
        pub const FIELDS: &[FieldInfo] = &[
            $(
                FieldInfo {
                    name: stringify!($name),
                    snapshot: $snapshot,
                    columns: &$columns,
                    unit: $unit,
                    evolution: Evolution::$evolution,
                    presence: Presence::$presence,
                    requirement: Requirement::$requirement,
                    hashed: $hashed,
                },
            )*
        ];

        impl<S: RheologyState> Particles<S> {
            /// An empty store.
            pub fn new() -> Self {
                Self { $( $name: Vec::new(), )* rheology_state: Vec::new() }
            }

            /// Append one particle.
            pub fn push(&mut self, $p: ParticleInit<S>) {
                let $id = self.len() as u64;
                $( self.$name.push($init); )*
                self.rheology_state.push($p.rheology_state);
            }

            /// Reorder: particle `k` of the result is particle `order[k]` of the
            /// input. `order` must be a permutation of `0..len`. Fields left
            /// empty (the integrator's copy holds only those it restores)
            /// stay empty.
            pub fn permute(&mut self, order: &[usize]) {
                assert_eq!(order.len(), self.len(), "permutation length");
                $( sped_math::order::permute(&mut self.$name, order); )*
                sped_math::order::permute(&mut self.rheology_state, order);
            }

            /// Check the initial values against each field's [`Requirement`].
            pub fn validate(&self) -> Result<(), SpedError> {
                for i in 0..self.len() {
                    $(
                        let v = &self.$name[i];
                        let (ok, expected) = match Requirement::$requirement {
                            Requirement::Positive => (v.is_finite() && v.component(0) > 0.0, "finite and > 0"),
                            Requirement::Finite => (v.is_finite(), "finite"),
                            Requirement::Any => (true, ""),
                        };
                        if !ok {
                            let value = if v.is_finite() { v.component(0) } else { first_bad(v) };
                            return Err(SpedError::InvalidParticle {
                                particle: i,
                                field: stringify!($name),
                                value,
                                expected,
                            });
                        }
                    )*
                }
                Ok(())
            }

            /// The first field of particle `i` that evolves and is not
            /// finite, with its first bad component (the rheology state
            /// last, as `NaN`).
            #[inline(always)]
            pub(crate) fn first_non_finite(&self, i: usize) -> Option<(&'static str, f64)> {
                $(
                    if Evolution::$evolution != Evolution::Constant && !self.$name[i].is_finite() {
                        return Some((stringify!($name), first_bad(&self.$name[i])));
                    }
                )*
                if !self.rheology_state[i].is_finite() {
                    return Some(("rheology_state", f64::NAN));
                }
                None
            }

            /// Copy the fields the integrators restart a step from (drifted
            /// and kicked ones, the stress only `with_stress`, and the
            /// rheology state) into `saved`, reusing its memory.
            pub(crate) fn save_into(&self, saved: &mut Self, with_stress: bool) {
                $(
                    if matches!(Evolution::$evolution, Evolution::Drifted | Evolution::Kicked)
                        && (Presence::$presence == Presence::Always || with_stress)
                    {
                        saved.$name.clone_from(&self.$name);
                    }
                )*
                saved.rheology_state.clone_from(&self.rheology_state);
            }

            /// Bytes held (capacity, not length).
            pub(crate) fn bytes(&self) -> usize {
                fn b<T>(v: &Vec<T>) -> usize {
                    v.capacity() * std::mem::size_of::<T>()
                }
                0 $( + b(&self.$name) )* + b(&self.rheology_state)
            }

            /// Append every field, in the table's order, then the rheology state.
            pub(crate) fn encode(&self, out: &mut Encoder) {
                $( for v in &self.$name { v.encode(out); } )*
                for s in &self.rheology_state {
                    s.encode(out);
                }
            }

            /// Read back `n` particles of what [`Particles::encode`] wrote.
            pub(crate) fn decode(d: &mut Decoder<'_>, n: usize) -> Result<Self, DecodeError> {
                fn many<T>(n: usize, mut f: impl FnMut() -> Result<T, DecodeError>) -> Result<Vec<T>, DecodeError> {
                    let mut v = Vec::with_capacity(n);
                    for _ in 0..n {
                        v.push(f()?);
                    }
                    Ok(v)
                }
                Ok(Self {
                    $( $name: many(n, || <$ty as FieldValue>::decode(d))?, )*
                    rheology_state: many(n, || S::decode(d))?,
                })
            }

            /// Feed particle `i`'s hashed fields, in order, then its
            /// rheology state, into the digest `h`.
            // Used by sped-core's state digest.
            #[doc(hidden)]
            pub fn hash_particle(&self, i: usize, h: &mut u64) {
                $(
                    if $hashed {
                        let v = &self.$name[i];
                        crate::diagnostics::hash_f64(h, (0..<$ty as FieldValue>::COMPONENTS).map(|k| v.component(k)));
                    }
                )*
                let st = &self.rheology_state[i];
                crate::diagnostics::hash_f64(h, (0..S::FIELD_COUNT).map(|k| st.field(k)));
            }

            /// Every field whose snapshot name `includes` accepts but the
            /// positions, in the table's order: its info, its components per
            /// particle, and its values as vectors or tensors where it is one.
            // Used by sped-io's snapshot writers.
            #[doc(hidden)]
            pub fn snapshot_fields(&self, includes: impl Fn(&str) -> bool) -> Vec<SnapshotField<'_>> {
                let mut out = Vec::new();
                let mut row = 0;
                $(
                    if stringify!($name) != "position" && includes($snapshot) {
                        let values = &self.$name;
                        out.push(SnapshotField {
                            info: FIELDS[row],
                            columns: FIELDS[row].columns.to_vec(),
                            components: (0..<$ty as FieldValue>::COMPONENTS)
                                .map(|k| values.iter().map(|v| v.component(k)).collect())
                                .collect(),
                            integer: <$ty as FieldValue>::INTEGER,
                            vectors: <$ty as FieldValue>::as_vectors(values),
                            tensors: <$ty as FieldValue>::as_tensors(values),
                        });
                    }
                    row += 1;
                )*
                debug_assert_eq!(row, FIELDS.len());
                for (k, name) in (0..S::FIELD_COUNT).map(|k| (k, S::field_name(k))) {
                    if includes(name) {
                        out.push(SnapshotField {
                            info: FieldInfo {
                                name,
                                snapshot: name,
                                columns: &[],
                                unit: "1",
                                evolution: Evolution::Kicked,
                                presence: Presence::Always,
                                requirement: Requirement::Any,
                                hashed: true,
                            },
                            columns: vec![name],
                            components: vec![self.rheology_state.iter().map(|s| s.field(k)).collect()],
                            integer: S::field_is_integer(k),
                            vectors: None,
                            tensors: None,
                        });
                    }
                }
                out
            }
        }
    };
}

/// One field of a snapshot ([`Particles::snapshot_fields`]).
// Used by sped-io's snapshot writers.
#[doc(hidden)]
#[derive(Clone, Debug)]
pub struct SnapshotField<'a> {
    /// The field's table entry.
    pub info: FieldInfo,
    /// Its column names, one per component.
    pub columns: Vec<&'static str>,
    /// Its components, one column of values per component.
    pub components: Vec<Vec<f64>>,
    /// True for counts, ids and kinds (written as integers).
    pub integer: bool,
    /// The field as vectors, where it is one.
    pub vectors: Option<&'a [DVec3]>,
    /// The field as symmetric tensors, where it is one.
    pub tensors: Option<&'a [SymTensor]>,
}

particle_store! {
    (p, id)
    /// Positions `x`.
    position: DVec3 = p.position,
        Drifted, Always, Finite, hashed: true, snapshot: "position", columns: ["x", "y", "z"], unit: "m";
    /// Velocities `v`.
    velocity: DVec3 = p.velocity,
        Kicked, Always, Finite, hashed: true, snapshot: "velocity", columns: ["vx", "vy", "vz"], unit: "m/s";
    /// Masses `m`.
    mass: f64 = p.mass,
        Constant, Always, Positive, hashed: true, snapshot: "mass", columns: ["mass"], unit: "kg";
    /// Densities `ρ`.
    density: f64 = p.density,
        Kicked, Always, Positive, hashed: true, snapshot: "density", columns: ["density"], unit: "kg/m^3";
    /// Specific internal energies `u`.
    energy: f64 = p.energy,
        Kicked, Always, Finite, hashed: true, snapshot: "energy", columns: ["energy"], unit: "J/kg";
    /// Smoothing lengths `h` (recomputed each evaluation where they follow
    /// the density).
    smoothing_length: f64 = p.smoothing_length,
        Derived, Always, Positive, hashed: true, snapshot: "smoothing_length", columns: ["smoothing_length"],
        unit: "m";
    /// Deviatoric stresses `S`.
    deviatoric_stress: SymTensor = p.deviatoric_stress,
        Kicked, WithStress, Finite, hashed: true, snapshot: "stress",
        columns: ["s_xx", "s_yy", "s_zz", "s_xy", "s_xz", "s_yz"], unit: "Pa";
    /// Material indices.
    material: u32 = p.material,
        Constant, Always, Any, hashed: false, snapshot: "material", columns: ["material"], unit: "1";
    /// Free or boundary.
    kind: ParticleKind = p.kind,
        Constant, Always, Any, hashed: false, snapshot: "kind", columns: ["kind"], unit: "1";
    /// Persistent identities (the order of insertion).
    id: u64 = id,
        Constant, Always, Any, hashed: false, snapshot: "id", columns: ["id"], unit: "1";
    /// Pressure (derived, valid after a derivative evaluation).
    pressure: f64 = 0.0,
        Derived, Always, Any, hashed: false, snapshot: "pressure", columns: ["pressure"], unit: "Pa";
    /// Sound speed (derived).
    sound_speed: f64 = 0.0,
        Derived, Always, Any, hashed: false, snapshot: "sound_speed", columns: ["sound_speed"], unit: "m/s";
}

impl<S: RheologyState> Particles<S> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Total mass.
    pub fn total_mass(&self) -> f64 {
        crate::diagnostics::ordered_sum(&self.mass, |m| *m)
    }
}

/// 63-bit Morton (Z-order) key of a point inside `[lo, lo + extent)`, 21 bits
/// per axis; unused axes contribute zero.
pub fn morton_key(p: DVec3, lo: DVec3, inv_extent: DVec3) -> u64 {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f00000000ffff;
        v = (v | v << 16) & 0x1f0000ff0000ff;
        v = (v | v << 8) & 0x100f00f00f00f00f;
        v = (v | v << 4) & 0x10c30c30c30c30c3;
        v = (v | v << 2) & 0x1249249249249249;
        v
    }
    let q = |x: f64, l: f64, inv: f64| -> u64 {
        let t = ((x - l) * inv).clamp(0.0, 1.0 - 1e-12);
        (t * 2_097_152.0) as u64
    };
    spread(q(p.x, lo.x, inv_extent.x))
        | spread(q(p.y, lo.y, inv_extent.y)) << 1
        | spread(q(p.z, lo.z, inv_extent.z)) << 2
}

/// The permutation that sorts particles by material and then along a
/// Z-order curve, so each material is one contiguous range and neighbours
/// are close in memory.
pub fn material_morton_order<S: RheologyState>(p: &Particles<S>) -> Vec<usize> {
    let n = p.len();
    if n == 0 {
        return Vec::new();
    }
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for x in &p.position {
        lo = lo.min(*x);
        hi = hi.max(*x);
    }
    let ext = (hi - lo).max(DVec3::splat(1e-300));
    let inv = DVec3::new(1.0 / ext.x, 1.0 / ext.y, 1.0 / ext.z);
    let mut keys: Vec<(u32, u64, usize)> =
        (0..n).map(|i| (p.material[i], morton_key(p.position[i], lo, inv), i)).collect();
    keys.sort_unstable();
    keys.into_iter().map(|k| k.2).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_moves_every_field_together() {
        let mut p: Particles<()> = Particles::new();
        for k in 0..5 {
            let mut init = ParticleInit::new(DVec3::new(k as f64, 0.0, 0.0), 1.0 + k as f64, 1.0, 0.1, (k % 2) as u32);
            init.energy = 10.0 * k as f64;
            p.push(init);
        }
        let order = material_morton_order(&p);
        p.permute(&order);
        // Materials contiguous: 0,0,0,1,1.
        assert_eq!(p.material, vec![0, 0, 0, 1, 1]);
        for i in 0..5 {
            let k = p.id[i] as f64;
            assert_eq!(p.mass[i], 1.0 + k);
            assert_eq!(p.energy[i], 10.0 * k);
            assert_eq!(p.position[i].x, k);
        }
    }

    fn sample() -> Particles<()> {
        let mut p: Particles<()> = Particles::new();
        for k in 0..4 {
            let mut init = ParticleInit::new(DVec3::new(k as f64, 0.5, -1.0), 1.0 + k as f64, 2.0, 0.1, k % 2);
            init.velocity = DVec3::new(0.1, -0.2 * k as f64, 0.3);
            init.energy = 3.0 * k as f64;
            init.deviatoric_stress = SymTensor { xx: 1.0, yy: -2.0, zz: 1.0, xy: k as f64, xz: 0.5, yz: -0.5 };
            init.kind = if k == 3 { ParticleKind::Boundary } else { ParticleKind::Free };
            p.push(init);
        }
        p
    }

    #[test]
    fn the_table_describes_every_field_once() {
        let p = sample();
        let mut names: Vec<&str> = FIELDS.iter().map(|f| f.snapshot).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), FIELDS.len(), "one snapshot name per field");
        // Every field is in the snapshot with its columns, in the table's
        // order (the positions are the points).
        let all = p.snapshot_fields(|_| true);
        assert_eq!(all.len(), FIELDS.len() - 1);
        for (f, info) in all.iter().zip(&FIELDS[1..]) {
            assert_eq!(f.info, *info);
            assert_eq!(f.components.len(), f.columns.len(), "{}", info.name);
            assert!(f.components.iter().all(|c| c.len() == p.len()));
        }
        assert_eq!(all[0].vectors.map(|v| v[2]), Some(p.velocity[2]));
        let stress = all.iter().find(|f| f.info.snapshot == "stress").unwrap();
        assert_eq!(stress.tensors.map(|t| t[1]), Some(p.deviatoric_stress[1]));
        assert_eq!(stress.components[3][2], 2.0, "s_xy of particle 2");
        // The bytes of every field (two vectors, seven f64, the tensor,
        // material and kind), at least the particles' and at most what
        // doubling capacities hold.
        let per_particle = 2 * 24 + 7 * 8 + 48 + 4 + 1;
        assert!((4 * per_particle..=8 * per_particle).contains(&p.bytes()), "{}", p.bytes());
    }

    #[test]
    fn the_codec_round_trips_every_field_bit_for_bit() {
        let p = sample();
        let mut e = Encoder::new();
        p.encode(&mut e);
        let bytes = e.into_bytes();
        let mut d = Decoder::new(&bytes);
        let q: Particles<()> = Particles::decode(&mut d, p.len()).unwrap();
        assert_eq!(d.remaining(), 0);
        let (mut a, mut b) = (0u64, 0u64);
        for i in 0..p.len() {
            p.hash_particle(i, &mut a);
            q.hash_particle(i, &mut b);
        }
        assert_eq!(a, b);
        assert_eq!((q.material, q.kind, q.id), (p.material.clone(), p.kind.clone(), p.id.clone()));
        assert_eq!((q.pressure, q.sound_speed), (p.pressure.clone(), p.sound_speed.clone()));
    }

    #[test]
    fn the_finiteness_check_names_the_first_bad_evolving_field() {
        let mut p = sample();
        assert_eq!(p.first_non_finite(1), None);
        // Constant fields are checked once, at the start (`validate`).
        p.mass[1] = f64::NAN;
        assert_eq!(p.first_non_finite(1), None);
        p.deviatoric_stress[1].xy = f64::INFINITY;
        assert_eq!(p.first_non_finite(1), Some(("deviatoric_stress", f64::INFINITY)));
        p.velocity[1].y = f64::NEG_INFINITY;
        assert_eq!(p.first_non_finite(1), Some(("velocity", f64::NEG_INFINITY)));
        // Saving copies the drifted and kicked fields only, the stress only
        // with a stressed rheology.
        let mut saved = Particles::new();
        p.save_into(&mut saved, false);
        assert_eq!((saved.position.len(), saved.velocity.len(), saved.energy.len()), (4, 4, 4));
        assert!(saved.mass.is_empty() && saved.smoothing_length.is_empty() && saved.deviatoric_stress.is_empty());
        p.save_into(&mut saved, true);
        assert_eq!(saved.deviatoric_stress.len(), 4);
    }

    #[test]
    fn validate_names_field() {
        let mut p: Particles<()> = Particles::new();
        p.push(ParticleInit::new(DVec3::ZERO, 1.0, -1.0, 0.1, 0));
        match p.validate() {
            Err(SpedError::InvalidParticle { particle: 0, field: "density", .. }) => {}
            other => panic!("{other:?}"),
        }
    }
}
