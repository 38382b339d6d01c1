//! railrough-io
