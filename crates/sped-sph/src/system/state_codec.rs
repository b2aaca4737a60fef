//! The system's part of a checkpoint: what [`SphSystem`] carries between
//! steps, written and read back in a fixed order.

use super::{Neighbour, OwnTerms, Pass1, Pass2, SphSystem};
use crate::particles::Particles;
use crate::scheme::{Scheme, StateOf, TermStateOf};
use sped_gravity::Gravity;
use sped_integrators::StepLimit;
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::{SymTensor, Tensor3};
use sped_rheology::RheologyState;

impl<S: Scheme> SphSystem<S> {
    /// Append everything a resumed run needs to continue bit for bit (after
    /// the simulation's clock, which it writes first): the
    /// particles, the derivatives of the last evaluation (the integrators
    /// start each step from them, and they were taken at the predicted
    /// state, so they cannot be recomputed from the stored one), the
    /// step limits, the counters and the gravity model's carried state.
    // Used by sped-core's checkpoints and resume.
    #[doc(hidden)]
    pub fn encode_state(&self, out: &mut Encoder) {
        out.u64(self.evaluations);
        out.vec3(self.gravity_torque);
        out.vec3(self.gravity_angular_impulse);
        out.f64(self.dissipation_power);
        out.f64(self.dissipated);
        out.f64(self.deviatoric_power);
        out.f64(self.deviatoric_work);
        encode_step_limit(out, self.limits.courant);
        encode_step_limit(out, self.limits.force);
        encode_step_limit(out, self.limits.relative_change);
        self.particles.encode(out);
        for a in &self.acceleration {
            out.vec3(*a);
        }
        for p in &self.pass1 {
            encode_sym(out, &p.stress_rate);
            out.f64(p.density_rate);
            out.f64(p.longitudinal_speed);
        }
        out.u64(self.correction.len() as u64);
        for c in &self.correction {
            for row in &c.m {
                for v in row {
                    out.f64(*v);
                }
            }
        }
        for p in &self.pass2 {
            out.f64(p.energy_rate);
            out.f64(p.signal_speed);
            out.vec3(p.drift);
        }
        for r in &self.state_rate {
            r.encode(out);
        }
        for (state, rate) in self.term_state.iter().zip(&self.term_rate) {
            state.encode(out);
            rate.encode(out);
        }
        let mut g = Encoder::new();
        self.gravity.save_state(&mut g);
        out.blob(g.bytes());
    }

    /// Read back what [`SphSystem::encode_state`] wrote into a system
    /// built for `n` particles; the neighbour lists are left invalid and
    /// are rebuilt at the next evaluation.
    // Used by sped-core's checkpoints and resume.
    #[doc(hidden)]
    pub fn restore_state(&mut self, input: &mut Decoder<'_>, n: usize) -> Result<(), DecodeError> {
        self.evaluations = input.u64()?;
        self.gravity_torque = input.vec3()?;
        self.gravity_angular_impulse = input.vec3()?;
        self.dissipation_power = input.f64()?;
        self.dissipated = input.f64()?;
        self.deviatoric_power = input.f64()?;
        self.deviatoric_work = input.f64()?;
        self.limits.courant = decode_step_limit(input)?;
        self.limits.force = decode_step_limit(input)?;
        self.limits.relative_change = decode_step_limit(input)?;
        self.particles = decode_particles(input, n)?;
        self.acceleration = (0..n).map(|_| input.vec3()).collect::<Result<_, _>>()?;
        self.pass1 = (0..n)
            .map(|_| {
                let stress_rate = decode_sym(input)?;
                let density_rate = input.f64()?;
                let longitudinal_speed = input.f64()?;
                // The stress power, the consistent form's own force and the
                // Courant signal speed ([`OwnTerms`]) are read only by the
                // pass 2 of their own evaluation (they are in the stored
                // energy rate and signal speed): not kept.
                Ok(Pass1 { stress_rate, density_rate, longitudinal_speed })
            })
            .collect::<Result<_, DecodeError>>()?;
        let kept = input.len(n)?;
        self.correction = (0..kept)
            .map(|_| {
                let mut c = Tensor3::ZERO;
                for row in &mut c.m {
                    for v in row {
                        *v = input.f64()?;
                    }
                }
                Ok(c)
            })
            .collect::<Result<_, DecodeError>>()?;
        self.pass2 = (0..n)
            .map(|_| {
                // (The heating is summed into `dissipation_power`, stored above.)
                Ok(Pass2 {
                    energy_rate: input.f64()?,
                    signal_speed: input.f64()?,
                    drift: input.vec3()?,
                    dissipation: 0.0,
                })
            })
            .collect::<Result<_, DecodeError>>()?;
        self.state_rate = (0..n).map(|_| StateOf::<S>::decode(input)).collect::<Result<_, _>>()?;
        (self.term_state, self.term_rate) = (0..n)
            .map(|_| Ok((TermStateOf::<S>::decode(input)?, TermStateOf::<S>::decode(input)?)))
            .collect::<Result<(Vec<_>, Vec<_>), DecodeError>>()?;
        let blob = input.blob()?;
        let mut g = Decoder::new(blob);
        self.gravity.restore_state(&mut g)?;
        if g.remaining() != 0 {
            return Err(input.error(format!("{} bytes of gravity state left unread", g.remaining())));
        }
        self.own = vec![OwnTerms::default(); n];
        self.neighbour = vec![Neighbour::default(); n];
        self.volume = vec![0.0; n];
        self.lists.valid = false;
        Ok(())
    }
}

fn encode_sym(out: &mut Encoder, s: &SymTensor) {
    for v in s.to_array() {
        out.f64(v);
    }
}

fn decode_sym(d: &mut Decoder<'_>) -> Result<SymTensor, DecodeError> {
    Ok(SymTensor { xx: d.f64()?, yy: d.f64()?, zz: d.f64()?, xy: d.f64()?, xz: d.f64()?, yz: d.f64()? })
}

fn encode_step_limit(out: &mut Encoder, l: StepLimit) {
    out.f64(l.value);
    out.u64(l.particle as u64);
}

fn decode_step_limit(d: &mut Decoder<'_>) -> Result<StepLimit, DecodeError> {
    let value = d.f64()?;
    let particle = d.u64()?;
    Ok(StepLimit { value, particle: usize::try_from(particle).unwrap_or(usize::MAX) })
}

/// Every field of the store, field by field.
fn decode_particles<S: RheologyState>(d: &mut Decoder<'_>, n: usize) -> Result<Particles<S>, DecodeError> {
    // Refuse before allocating if the block cannot hold n particles.
    if d.remaining() / 200 < n {
        return Err(d.error(format!("{} bytes cannot hold {n} particles", d.remaining())));
    }
    Particles::decode(d, n)
}
