//! The policy_manager node: a library of policies, the active one latched, swaps on request and on leg faults
