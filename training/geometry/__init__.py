"""The package's one geometry layer: quaternions (``quaternion``), forward kinematics (``fk``), body and hip
height (``height``). Torch functions, each with a numpy version named ``*_np`` that runs the torch one.

Conventions (stated once, in ``quaternion``): quaternions ``(w, x, y, z)``, Hamilton product, standard form
w >= 0; centimetres, Y up; ``global_j = global_parent * local_j``, ``pos_j = pos_parent + rotate(global_parent,
offset_j)``. Nothing here reads files or knows about training.
"""
