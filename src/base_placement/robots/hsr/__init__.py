"""The HSR-like robot: its profile (``profile.yaml``) and reachability model (``reach.npz``).

Its simulated model, controller and pickup are the simulator's (:mod:`base_placement.sim.hsr`,
:mod:`base_placement.sim.pickup`), and ``base-placement reach --robot hsr`` computes its model
there (:mod:`base_placement.sim.reach_model`).
"""
