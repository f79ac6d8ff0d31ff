"""Demonstrations of the paper's figures; run as ``python -m mnhs_taichi.demos.<name>``."""
