//! railrough-fit
