//! IPOPT reference solver (placeholder until the FFI lands).
