//! File formats other tools open: NumPy `.npy` arrays ([`npy`]) and VTK XML ImageData for
//! ParaView ([`vti`]). Pure encoders into a `Write`; which tables a run writes, and where, is
//! [`crate::report`]'s business.

pub mod npy;
pub mod vti;
