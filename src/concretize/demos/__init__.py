"""The demonstrations behind `concretize demo` and `show`: the paper's packing story (Fig. 1, `packing_demo`),
the robot packing scenario (IV.B, Fig. 3, `robot_packing`) and the drawings of plans (`visual`).
"""
