//! Simulation of the cell's inputs. For now, camera frames of parts lying on the light table
//! with the defects of a real backlit frame ([`frames`]); the simulated light table of the
//! vision issue grows here.

pub mod frames;
pub mod optics;
