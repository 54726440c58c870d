"""The HSR-like robot: its profile (``profile.yaml``), its reachability model (``reach.npz``) and
the model's computation (:mod:`.reach_model`, ``base-placement reach --robot hsr``).

Its simulated model, controller and pickup are the simulator's default robot
(:mod:`base_placement.sim.hsr`, :mod:`base_placement.sim.pickup`).
"""
