"""Taichi kernels of mnhs-taichi. They import only Taichi and never start it (see mnhs_taichi.init)."""
