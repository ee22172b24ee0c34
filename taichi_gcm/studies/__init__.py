"""Studies over many runs: the Table 2 campaign, the error-against-run-time study and the
committed study's error bounds for a run's settings."""
