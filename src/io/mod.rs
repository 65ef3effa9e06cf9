//! Readers and writers of the real input and output formats. Readers are generic over
//! `Read`, writers over `Write`; the `*_file` helpers attach the path to every error.

pub mod ges;
pub mod masks;
pub mod outline;
pub mod output;
pub mod pilong;
pub mod ply;
pub mod report;
