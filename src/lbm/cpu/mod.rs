//! The f64 CPU reference of the LBM: one function per GPU pass, same name and shape
//! (vello's layout): `overburden`, `stream_collide`, `stream_collide_plain`, `surface_exchange`, `surface_mark`, `surface_convert`,
//! `surface_finalize`, `macroscopic`.

pub mod macroscopic;
pub mod overburden;
pub mod stream_collide;
pub mod stream_collide_plain;
pub mod surface_convert;
pub mod surface_exchange;
pub mod surface_finalize;
pub mod surface_mark;
