//! What `bondsim sweep` needs besides the library: the figures it draws
//! from `results.csv`.

pub mod figures;
