"""The pure NumPy/SciPy core: geometry, maps, clouds, planner, ranking, executor. No I/O."""
