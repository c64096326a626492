"""Motion cueing: vestibular perception, the MPC cueing algorithm and the classical washout.

Knows nothing of MuJoCo; reads only the platform limits table (:mod:`platform_model.limits`).
"""
