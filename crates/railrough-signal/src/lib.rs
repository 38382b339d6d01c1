//! railrough-signal
