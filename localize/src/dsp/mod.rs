//! Signal processing of the sensing front-end.

pub mod bandpass;
pub mod deconvolution;
pub mod dispersion;
pub mod envelope;
pub mod peaks;
pub mod spectral_filter;
