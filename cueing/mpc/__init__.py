"""The MPC cueing algorithm: configuration, Wang's condensed prediction, the QP and its backends."""
