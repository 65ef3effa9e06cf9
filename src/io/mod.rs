//! Readers and writers of the real input and output formats. Readers are generic over
//! `Read`, writers over `Write`; the `*_file` helpers attach the path to every error.
