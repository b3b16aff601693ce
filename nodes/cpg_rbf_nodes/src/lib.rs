//! The node executables live in src/bin/; this library holds what their tests share.
