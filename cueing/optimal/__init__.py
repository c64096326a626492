"""The offline-optimal cueing: the MPC's problem solved over the whole run with the whole target known."""
