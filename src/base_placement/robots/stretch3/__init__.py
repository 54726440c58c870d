"""Hello Robot's Stretch 3: its MuJoCo model, compiled from the URDF that PyPI's
``hello-robot-stretch-urdf`` installs (:mod:`.model`), and its reachability model
(:mod:`.reach_model`, shipped as ``reach.npz``). Nothing here is imported by the core."""
