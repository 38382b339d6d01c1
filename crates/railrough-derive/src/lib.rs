//! railrough-derive
