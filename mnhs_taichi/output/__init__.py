"""What a run hands the user: the Rerun recordings (``recording``), path files (``pathfile``), the
one-screen summary (``summary``), progress on the terminal (``progress``) and atomic file writes
(``files``). These record what they are handed and compute nothing the planner knows."""
