//! Mechanisms: joints, closed chains, the paper's examples.
