"""The alpha/beta study the paper left open (section VII), on Optuna: ``python -m mnhs_taichi.study``.

``problems`` (map families and their exact optima), ``space`` (what is searched), ``runner`` (the
objective, the storage, the workers), ``report`` (CSV, figures, the summary), ``cli`` (the command
line). Needs the ``study`` extra: ``pip install -e ".[study]"``.
"""
