//! The cpg_rbf_controller node: runs the CPG-RBF network at the control rate and publishes joint trajectories
