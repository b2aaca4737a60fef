//! Shared mathematics of sped: the spatial [`Dimension`] type parameter and
//! the small tensors of continuum mechanics ([`SymTensor`], [`Tensor3`],
//! [`Spin`]) that glam does not provide.
//!
//! Every vector in sped is a [`glam::DVec3`]. In 2D (plane strain) and 1D
//! (uniaxial strain) the unused components stay exactly zero: gradients of
//! the kernel have no component along an unused axis, so the strain rate has
//! none either. A 3×3 stress tensor therefore carries `S_zz` of plane strain
//! for free (its rate is `-2μ/3 tr ε̇`, the plane-strain value), and it enters
//! `J2` and the energy without special cases.
#![warn(missing_docs)]

pub mod bytes;
mod dim;
pub mod error;
pub mod lanes;
pub mod order;
pub mod state;
mod tensor;

pub use dim::{D1, D2, D3, Dimension};
pub use error::{ParameterError, ParamsError};
pub use glam::DVec3;
pub use state::ModelState;
pub use tensor::{Spin, SymTensor, Tensor3};
