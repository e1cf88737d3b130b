"""A run: its settings, the optimizer, the loop that makes and checks each
trial, the trial record and the run directory, and what a finished run
decides (best, top set, the expression library)."""
