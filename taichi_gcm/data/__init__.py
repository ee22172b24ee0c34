"""Package data that a run reads: the committed study tables (``study.json``, ``study-coarse.json``)."""
