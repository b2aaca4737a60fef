//! Helpers to lay out particles.

use crate::particles::{ParticleInit, ParticleKind, Particles};
use sped_eos::EquationOfState;
use sped_math::{DVec3, Dimension, ParameterError};
use sped_rheology::RheologyState;

/// Rows of a lattice of spacing `dx` across `width`: the centres
/// `lo + (i + ½) dx < hi`, with a round-off allowance of 1e-9 spacings so
/// that an integer width keeps its last row (a float: a count beyond any
/// machine is still a number).
fn rows(width: f64, dx: f64) -> f64 {
    (width / dx - 0.5 - 1e-9).ceil().max(0.0)
}

/// Cell-centred points of a square (2D) or cubic (3D) lattice of spacing
/// `dx` inside the box `[lo, hi)` that satisfy `inside`. Unused axes are 0.
/// A box an integer number of spacings wide is filled exactly: the first
/// row sits `dx/2` inside `lo`, the last `dx/2` inside `hi`. Otherwise the
/// rows whose centres lie in the box are kept (never a point outside it),
/// and a box narrower than `dx/2` holds none.
pub fn lattice<D: Dimension>(lo: DVec3, hi: DVec3, dx: f64, inside: impl Fn(DVec3) -> bool) -> Vec<DVec3> {
    let count = |k: usize| -> usize { if k < D::DIM { rows(hi[k] - lo[k], dx) as usize } else { 1 } };
    let (nx, ny, nz) = (count(0), count(1), count(2));
    let mut out = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let mut p = DVec3::new(
                    lo.x + (i as f64 + 0.5) * dx,
                    lo.y + (j as f64 + 0.5) * dx,
                    lo.z + (k as f64 + 0.5) * dx,
                );
                for a in D::DIM..3 {
                    p[a] = 0.0;
                }
                if inside(p) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// Points of a hexagonal close packing inside the ball of `radius` about
/// `centre`, with one point per volume `dx³` (nearest-neighbour distance
/// `2^{1/6} dx`), so a [`Body`] of the same `dx` gives each particle
/// mass `ρ dx³` and the body its mass `ρ V`. The lattice has a point at the
/// centre; its close-packed layers are normal to z.
pub fn hcp_ball(centre: DVec3, radius: f64, dx: f64) -> Vec<DVec3> {
    let a = dx * 2f64.powf(1.0 / 6.0);
    let (sx, sy, sz) = (a, a * 3f64.sqrt() / 2.0, a * (2.0f64 / 3.0).sqrt());
    // (Past the radius along every axis: the layers' spacing `sz` is the
    // smallest; bounded by the row spacing `sy`, the layers would stop short
    // of the poles of a ball of more than about 32 spacings, 1.4 × 10⁵
    // points.)
    let n = (radius / sz).ceil() as i64 + 2;
    let mut out = Vec::new();
    for k in -n..=n {
        let layer = k.rem_euclid(2);
        for j in -n..=n {
            for i in -n..=n {
                let p = DVec3::new(
                    (i as f64 + 0.5 * (j.rem_euclid(2) as f64) + 0.5 * layer as f64) * sx,
                    (j as f64 + layer as f64 / 3.0) * sy,
                    k as f64 * sz,
                );
                if p.length_squared() <= radius * radius {
                    out.push(centre + p);
                }
            }
        }
    }
    out
}

/// Pressure at radius `r` inside a self-gravitating uniform sphere of
/// density `density` and radius `radius`: `P = (2/3) π G ρ² (R² − r²)`
/// (0 outside).
pub fn uniform_sphere_pressure(density: f64, radius: f64, r: f64, gravitational_constant: f64) -> f64 {
    (2.0 / 3.0 * std::f64::consts::PI * gravitational_constant * density * density * (radius * radius - r * r)).max(0.0)
}

/// The density at which `eos` gives `pressure` at specific energy `energy`,
/// by bisection on `[ρ0/2, 4ρ0]` (pressure increases with density there for
/// every equation of state of sped); relative accuracy 1e-14.
pub fn density_at_pressure<E: EquationOfState>(eos: &E, pressure: f64, energy: f64) -> Result<f64, ParameterError> {
    let rho0 = eos.reference_density();
    let (mut lo, mut hi) = (0.5 * rho0, 4.0 * rho0);
    let f = |rho: f64| eos.evaluate(rho, energy).pressure - pressure;
    if !(f(lo) <= 0.0 && f(hi) >= 0.0) {
        return Err(ParameterError::new(
            "density_at_pressure",
            "pressure",
            pressure,
            "reachable between ρ0/2 and 4ρ0 at the given energy",
        ));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * rho0 {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The region a [`Body`] fills.
#[derive(Clone, Debug)]
enum Shape {
    Sphere { centre: DVec3, radius: f64 },
    Block { lo: DVec3, hi: DVec3 },
    Points(Vec<DVec3>),
}

/// How a body's smoothing length is set.
#[derive(Clone, Copy, Debug)]
enum Smoothing {
    Factor(f64),
    Length(f64),
}

/// A body to add to a scene: a shape filled with particles of one spacing,
/// their material, density, kind and initial motion, built step by step and
/// placed with [`Body::add`] (or [`Body::add_hydrostatic`] for a
/// self-gravitating sphere in equilibrium).
///
/// ```
/// use sped_sph::scene::Body;
/// use sped_sph::Particles;
/// use sped_math::{D3, DVec3};
/// let mut particles = Particles::<()>::new();
/// let ball = Body::sphere(DVec3::ZERO, 1.0).spacing(0.1).density(2700.0).velocity(DVec3::X * 5.0);
/// let added = ball.add::<D3, _>(&mut particles)?;
/// assert_eq!(added.len(), particles.len());
/// assert!(particles.velocity.iter().all(|v| *v == DVec3::X * 5.0));
/// # Ok::<(), sped_math::ParameterError>(())
/// ```
///
/// Each particle gets the mass `ρ dx^d` (so the body has the mass `ρ V` of
/// its shape), the smoothing length `1.3 dx` unless set, material 0 and
/// [`ParticleKind::Free`] unless set, and the velocity `v + ω × (x − c)`
/// about the shape's centre `c` (a point set's centroid).
#[derive(Clone, Debug)]
#[must_use]
pub struct Body {
    shape: Shape,
    spacing: f64,
    smoothing: Smoothing,
    density: f64,
    energy: f64,
    material: u32,
    kind: ParticleKind,
    velocity: DVec3,
    angular_velocity: DVec3,
}

impl Body {
    fn new(shape: Shape) -> Self {
        Self {
            shape,
            spacing: f64::NAN,
            smoothing: Smoothing::Factor(1.3),
            density: f64::NAN,
            energy: 0.0,
            material: 0,
            kind: ParticleKind::Free,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        }
    }

    /// A ball: a hexagonal close packing in 3D ([`hcp_ball`]), the square
    /// lattice inside the disc in 2D.
    pub fn sphere(centre: DVec3, radius: f64) -> Self {
        Self::new(Shape::Sphere { centre, radius })
    }

    /// An axis-aligned block `[lo, hi)` filled by the cell-centred
    /// [`lattice`].
    pub fn block(lo: DVec3, hi: DVec3) -> Self {
        Self::new(Shape::Block { lo, hi })
    }

    /// Given points (e.g. a [`lattice`] with its own `inside` test), each
    /// the centre of a cell of the body's spacing.
    pub fn points(points: &[DVec3]) -> Self {
        Self::new(Shape::Points(points.to_vec()))
    }

    /// The particle spacing `dx` (required).
    pub fn spacing(mut self, dx: f64) -> Self {
        self.spacing = dx;
        self
    }

    /// The smoothing length as a multiple of the spacing (1.3).
    pub fn smoothing_factor(mut self, factor: f64) -> Self {
        self.smoothing = Smoothing::Factor(factor);
        self
    }

    /// The smoothing length itself, instead of a multiple of the spacing.
    pub fn smoothing_length(mut self, h: f64) -> Self {
        self.smoothing = Smoothing::Length(h);
        self
    }

    /// The density (required by [`Body::add`]; a hydrostatic sphere takes
    /// its own from the EOS).
    pub fn density(mut self, density: f64) -> Self {
        self.density = density;
        self
    }

    /// The specific internal energy (0).
    pub fn energy(mut self, energy: f64) -> Self {
        self.energy = energy;
        self
    }

    /// The material index (0).
    pub fn material(mut self, material: u32) -> Self {
        self.material = material;
        self
    }

    /// Free particles or boundary particles (which move with their
    /// velocity and transmit stress).
    pub fn kind(mut self, kind: ParticleKind) -> Self {
        self.kind = kind;
        self
    }

    /// The velocity of the whole body.
    pub fn velocity(mut self, velocity: DVec3) -> Self {
        self.velocity = velocity;
        self
    }

    /// A rigid spin about the shape's centre (rad/s).
    pub fn spin(mut self, angular_velocity: DVec3) -> Self {
        self.angular_velocity = angular_velocity;
        self
    }

    fn smoothing_length_value(&self) -> f64 {
        match self.smoothing {
            Smoothing::Factor(f) => f * self.spacing,
            Smoothing::Length(h) => h,
        }
    }

    fn check(&self, need_density: bool) -> Result<(), ParameterError> {
        use sped_math::error::require_positive;
        require_positive("Body", "spacing", self.spacing)?;
        require_positive("Body", "smoothing_length", self.smoothing_length_value())?;
        if need_density {
            require_positive("Body", "density", self.density)?;
        }
        for (name, v) in [("velocity", self.velocity), ("spin", self.angular_velocity)] {
            if !v.is_finite() {
                return Err(ParameterError::new("Body", name, v.max_element(), "finite components"));
            }
        }
        if !self.energy.is_finite() {
            return Err(ParameterError::new("Body", "energy", self.energy, "finite"));
        }
        match &self.shape {
            Shape::Sphere { centre, radius } => {
                require_positive("Body", "radius", *radius)?;
                if !centre.is_finite() {
                    return Err(ParameterError::new("Body", "centre", centre.max_element(), "finite components"));
                }
            }
            Shape::Block { lo, hi } => {
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(ParameterError::new("Body", "block", f64::NAN, "finite corners"));
                }
            }
            Shape::Points(_) => {}
        }
        Ok(())
    }

    /// The centre spins are taken about: a ball's centre, a block's middle,
    /// a point set's centroid.
    fn centre(&self) -> DVec3 {
        match &self.shape {
            Shape::Sphere { centre, .. } => *centre,
            Shape::Block { lo, hi } => 0.5 * (*lo + *hi),
            Shape::Points(pts) => pts.iter().copied().sum::<DVec3>() / pts.len().max(1) as f64,
        }
    }

    /// The shape's points for a `D`-dimensional scene, and its centre.
    fn place<D: Dimension>(&self) -> (Vec<DVec3>, DVec3) {
        let dx = self.spacing;
        match &self.shape {
            Shape::Sphere { centre, radius } => {
                let (c, r) = (*centre, *radius);
                let pts = if D::DIM == 3 {
                    hcp_ball(c, r, dx)
                } else {
                    lattice::<D>(c - DVec3::splat(r), c + DVec3::splat(r), dx, |x| (x - c).length_squared() <= r * r)
                };
                (pts, c)
            }
            Shape::Block { lo, hi } => (lattice::<D>(*lo, *hi, dx, |_| true), 0.5 * (*lo + *hi)),
            Shape::Points(pts) => {
                let c = pts.iter().copied().sum::<DVec3>() / pts.len().max(1) as f64;
                (pts.clone(), c)
            }
        }
    }

    /// How many particles the body will have in a `D`-dimensional scene,
    /// worked out without placing them (before anything is allocated, for
    /// the memory a scene needs): a block's lattice count exactly, a ball's
    /// volume over `dx^D` (its packing places one particle per `dx^D`, to
    /// the surface's error).
    pub fn estimated_count<D: Dimension>(&self) -> f64 {
        let dx = self.spacing;
        match &self.shape {
            Shape::Sphere { radius, .. } => {
                let r = radius / dx;
                if D::DIM == 3 { 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) } else { std::f64::consts::PI * r * r }
            }
            Shape::Block { lo, hi } => (0..D::DIM).map(|a| rows(hi[a] - lo[a], dx)).product(),
            Shape::Points(p) => p.len() as f64,
        }
    }

    /// The points the body's particles will have in a `D`-dimensional
    /// scene (to size per-particle data before [`Body::add_with`]). A
    /// sphere or block whose particles would carry less than half or more
    /// than twice its mass (a spacing too coarse for the shape: a ball of
    /// radius 0.04 at spacing 0.1 gets one particle of 3.7 times its mass)
    /// is refused, naming the spacing, as is one that holds none.
    pub fn positions<D: Dimension>(&self) -> Result<Vec<DVec3>, ParameterError> {
        sped_math::error::require_positive("Body", "spacing", self.spacing)?;
        let (points, _) = self.place::<D>();
        let volume = match self.shape {
            Shape::Sphere { radius, .. } if D::DIM == 3 => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
            Shape::Sphere { radius, .. } => std::f64::consts::PI * radius * radius,
            Shape::Block { lo, hi } => (0..D::DIM).map(|a| (hi[a] - lo[a]).max(0.0)).product(),
            Shape::Points(_) => f64::NAN,
        };
        let ratio = points.len() as f64 * D::pow(self.spacing) / volume;
        if points.is_empty() || (volume.is_finite() && !(0.5..=2.0).contains(&ratio)) {
            return Err(ParameterError::new(
                "Body",
                "spacing",
                self.spacing,
                "a spacing small enough for the shape (its particles must carry its mass to a factor 2)",
            ));
        }
        Ok(points)
    }

    /// Append the body's particles; returns their indices. An error names
    /// the parameter: a spacing, density or smoothing length that is not
    /// finite and positive, a non-finite velocity, spin or energy, or a
    /// shape that holds no particle at this spacing.
    pub fn add<D: Dimension, S: RheologyState>(
        &self,
        particles: &mut Particles<S>,
    ) -> Result<std::ops::Range<usize>, ParameterError> {
        self.add_with::<D, S>(particles, |_| {})
    }

    /// [`Body::add`], then `init` on each particle before it is stored (to
    /// set a stress, an energy, a velocity field or a rheology state per
    /// particle).
    pub fn add_with<D: Dimension, S: RheologyState>(
        &self,
        particles: &mut Particles<S>,
        mut init: impl FnMut(&mut ParticleInit<S>),
    ) -> Result<std::ops::Range<usize>, ParameterError> {
        self.check(true)?;
        let points = self.positions::<D>()?;
        let centre = self.centre();
        let mass = self.density * D::pow(self.spacing);
        self.fill(particles, &points, centre, |_| (mass, self.density), &mut init)
    }

    fn fill<S: RheologyState>(
        &self,
        particles: &mut Particles<S>,
        points: &[DVec3],
        centre: DVec3,
        mut mass_and_density: impl FnMut(usize) -> (f64, f64),
        init: &mut impl FnMut(&mut ParticleInit<S>),
    ) -> Result<std::ops::Range<usize>, ParameterError> {
        if points.is_empty() {
            return Err(ParameterError::new("Body", "spacing", self.spacing, "a spacing smaller than the body"));
        }
        let start = particles.len();
        let h = self.smoothing_length_value();
        for (k, &x) in points.iter().enumerate() {
            let v = self.velocity + self.angular_velocity.cross(x - centre);
            if !v.is_finite() {
                return Err(ParameterError::new("Body", "spin", self.angular_velocity.max_element(), "a finite speed"));
            }
            let (mass, rho) = mass_and_density(k);
            let mut p = ParticleInit::new(x, mass, rho, h, self.material);
            p.kind = self.kind;
            p.velocity = v;
            p.energy = self.energy;
            init(&mut p);
            particles.push(p);
        }
        Ok(start..particles.len())
    }

    /// A uniform sphere in hydrostatic equilibrium under its own gravity
    /// (Newtonian, constant `gravitational_constant`; 3D): the [`hcp_ball`]
    /// points, each particle's density chosen so that `eos` gives the
    /// pressure of [`uniform_sphere_pressure`] at its radius (at the body's
    /// energy), zero deviatoric stress, so the pressure alone carries the
    /// load. The particle mass is `ρ0 dx³`: the compression is tiny for rock
    /// (δρ/ρ0 ≈ 1e-4 at the centre of a 50 km basalt body), so the mean
    /// density is ρ0 to that order. Such a body must be run with the
    /// continuity equation for the density ([`crate::DensityMode::Continuity`]):
    /// the summation density's error at the surface (~10 %) is a thousand
    /// times the compression it must hold. The body's density is not used.
    pub fn add_hydrostatic<S: RheologyState, E: EquationOfState>(
        &self,
        particles: &mut Particles<S>,
        eos: &E,
        gravitational_constant: f64,
        mut init: impl FnMut(&mut ParticleInit<S>),
    ) -> Result<std::ops::Range<usize>, ParameterError> {
        self.check(false)?;
        let Shape::Sphere { centre, radius } = self.shape else {
            return Err(ParameterError::new("Body", "shape", f64::NAN, "a sphere for a hydrostatic body"));
        };
        let rho0 = eos.reference_density();
        let points = self.positions::<sped_math::D3>()?;
        let mut densities = Vec::with_capacity(points.len());
        for &x in &points {
            let pressure = uniform_sphere_pressure(rho0, radius, (x - centre).length(), gravitational_constant);
            densities.push(density_at_pressure(eos, pressure, self.energy)?);
        }
        // The mass is ρ0 dx³ whatever the compression.
        let dx = self.spacing;
        let mass = rho0 * dx * dx * dx;
        self.fill(particles, &points, centre, |k| (mass, densities[k]), &mut init)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::{D2, D3};

    /// A body places the shape's points with mass `ρ dx^d`, `h = 1.3 dx`
    /// unless set, and the velocity `v + ω × (x − c)` about the shape's
    /// centre; `init` comes last.
    #[test]
    fn bodies_place_their_shape() {
        let mut p = Particles::<()>::new();
        let (lo, hi) = (DVec3::ZERO, DVec3::new(1.0, 0.5, 0.0));
        let r = Body::block(lo, hi).spacing(0.1).density(1000.0).material(1).add::<D2, _>(&mut p).unwrap();
        assert_eq!(r, 0..50);
        assert_eq!(p.position, lattice::<D2>(lo, hi, 0.1, |_| true));
        assert!(p.mass.iter().all(|&m| m == 1000.0 * (0.1 * 0.1)) && p.material.iter().all(|&m| m == 1));
        assert!(p.smoothing_length.iter().all(|&h| h == 1.3 * 0.1));
        let (c, omega, v) = (DVec3::new(5.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 2.0), DVec3::X);
        let ball = Body::sphere(c, 1.0).spacing(0.25).density(2.0).velocity(v).spin(omega).smoothing_length(0.4);
        let r = ball.kind(ParticleKind::Boundary).add_with::<D3, _>(&mut p, |q| q.energy = 7.0).unwrap();
        assert_eq!(p.position[r.clone()], hcp_ball(c, 1.0, 0.25)[..]);
        for i in r {
            assert_eq!(p.velocity[i], v + omega.cross(p.position[i] - c));
            assert_eq!((p.energy[i], p.smoothing_length[i], p.kind[i]), (7.0, 0.4, ParticleKind::Boundary));
        }
    }

    /// Every missing or bad parameter is named, before anything is added.
    #[test]
    fn bodies_name_what_is_wrong() {
        let mut p = Particles::<()>::new();
        let named = |r: Result<std::ops::Range<usize>, ParameterError>| r.unwrap_err().name;
        let block = Body::block(DVec3::ZERO, DVec3::ONE);
        assert_eq!(named(block.clone().density(1.0).add::<D3, _>(&mut p)), "spacing");
        assert_eq!(named(block.clone().spacing(0.1).add::<D3, _>(&mut p)), "density");
        assert_eq!(named(block.clone().spacing(0.1).density(f64::NAN).add::<D3, _>(&mut p)), "density");
        assert_eq!(named(block.clone().spacing(5.0).density(1.0).add::<D3, _>(&mut p)), "spacing");
        assert_eq!(
            named(block.clone().spacing(0.1).density(1.0).velocity(DVec3::NAN).add::<D3, _>(&mut p)),
            "velocity"
        );
        let eos = sped_eos::LinearElastic::new(2700.0, 26.7e9).unwrap();
        assert_eq!(named(block.spacing(0.1).add_hydrostatic(&mut p, &eos, 6.674e-11, |_| {})), "shape");
        assert!(p.is_empty());
    }

    #[test]
    fn lattice_fills_box_exactly() {
        let pts = lattice::<D2>(DVec3::ZERO, DVec3::new(1.0, 0.2, 0.0), 0.02, |_| true);
        assert_eq!(pts.len(), 50 * 10);
        assert!(pts.iter().all(|p| p.z == 0.0));
        let pts = lattice::<D3>(DVec3::ZERO, DVec3::splat(1.0), 0.25, |p| p.x < 0.5);
        assert_eq!(pts.len(), 2 * 4 * 4);
    }

    #[test]
    fn lattice_never_places_a_point_outside_its_box() {
        // A 0.4 m box at spacing 10 holds no centre (it got one at (5, 5, 5)).
        assert!(lattice::<D3>(DVec3::ZERO, DVec3::splat(0.4), 10.0, |_| true).is_empty());
        // Fractional widths: the rows whose centres fit, every point inside.
        for (width, rows) in [(2.4, 2), (2.5, 2), (2.6, 3), (3.0, 3), (0.3 / 0.1, 3), (0.7 / 0.1, 7)] {
            let hi = DVec3::new(width, 1.0, 1.0);
            let pts = lattice::<D3>(DVec3::ZERO, hi, 1.0, |_| true);
            assert_eq!(pts.len(), rows, "width {width}");
            assert!(pts.iter().all(|p| p.x >= 0.0 && p.x < width), "width {width}");
        }
    }

    #[test]
    fn hcp_ball_has_one_point_per_dx_cubed() {
        let pts = hcp_ball(DVec3::ZERO, 10.0, 1.0);
        let volume = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
        // Surface cells are cut: the count matches the volume to O(dx/R).
        assert!((pts.len() as f64 / volume - 1.0).abs() < 0.03, "{}", pts.len());
        let mut dmin = f64::INFINITY;
        for (i, a) in pts.iter().enumerate().take(200) {
            for b in &pts[i + 1..] {
                dmin = dmin.min((*a - *b).length());
            }
        }
        assert!((dmin - 2f64.powf(1.0 / 6.0)).abs() < 1e-9, "{dmin}");
        assert!(pts.contains(&DVec3::ZERO));
    }

    /// A large ball reaches its radius along every axis (within a lattice
    /// step: 2^{1/6} dx in a layer, `(2/3)^{1/2}` of that between layers)
    /// and holds its volume to O(dx/R), at 60 spacings (9 × 10⁵ points):
    /// with its layers counted at the in-layer row spacing, the poles would
    /// be cut off 2.2 % of the radius in.
    #[test]
    fn a_large_hcp_ball_is_round() {
        let r = 60.0;
        let pts = hcp_ball(DVec3::ZERO, r, 1.0);
        let a = 2f64.powf(1.0 / 6.0);
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            let reach = pts.iter().map(|p| p.dot(axis)).fold(0.0, f64::max);
            assert!(reach > r - a && reach <= r, "{axis}: {reach}");
        }
        let volume = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        assert!((pts.len() as f64 / volume - 1.0).abs() < 3.0 / r, "{} of {volume}", pts.len());
    }

    #[test]
    fn hydrostatic_density_inverts_the_eos() {
        let eos = sped_eos::Tillotson::new(sped_eos::TillotsonParameters::BASALT).unwrap();
        let pc = uniform_sphere_pressure(2700.0, 50e3, 0.0, 6.674e-11);
        // The seed's central pressure of a 50 km basalt body.
        assert!((pc / 2.55e6 - 1.0).abs() < 2e-3, "{pc}");
        let rho = density_at_pressure(&eos, pc, 0.0).unwrap();
        assert!((eos.evaluate(rho, 0.0).pressure / pc - 1.0).abs() < 1e-9);
        assert!((rho / 2700.0 - 1.0 - pc / 26.7e9).abs() < 1e-6);
        assert!(density_at_pressure(&eos, 1e14, 0.0).is_err());
    }
}
