//! Synthetic scenes (being written)
