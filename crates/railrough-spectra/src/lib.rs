//! railrough-spectra
