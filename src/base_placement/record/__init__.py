"""Recordings of runs for Foxglove: MCAP files and a live WebSocket (``foxglove-sdk``).

A run hands the recorder plain data (:mod:`base_placement.record.tape`); the recorder
(:mod:`base_placement.record.recorder`) writes it as Foxglove messages on the run's own clock,
with the messages built in :mod:`base_placement.record.messages`. The viewer's layout is
``docs/foxglove_layout.json``.
"""
