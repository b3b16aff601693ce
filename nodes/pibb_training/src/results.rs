//! Learning curves and tables (filled in next).
