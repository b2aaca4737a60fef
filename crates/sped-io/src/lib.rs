//! The files of sped: particle snapshots as CSV, VTU (with a PVD
//! time-series index) and, with the feature `hdf5`, HDF5 with an XDMF
//! index ([`xdmf`]), each read back as a [`SnapshotTable`]; and the checkpoint format from which a run resumes bit for bit.
//! One writer, [`snapshot::write_snapshot`], takes the format and a
//! [`snapshot::SnapshotOptions`]; the observers that write series of them
//! during a run are in `sped-core`.
#![warn(missing_docs)]

pub mod checkpoint;
#[cfg(feature = "hdf5")]
pub mod hdf5_output;
pub mod snapshot;
pub mod xdmf;

pub use checkpoint::{Checkpoint, CheckpointHeader};
pub use snapshot::{FieldSet, SnapshotTable};
