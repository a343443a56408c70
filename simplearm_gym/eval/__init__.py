"""Evaluation: the harness, its statistics and the scoring of memory against the oracle."""
