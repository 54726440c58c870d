"""The planner benchmark and the straightforward reference implementation it is checked against."""
