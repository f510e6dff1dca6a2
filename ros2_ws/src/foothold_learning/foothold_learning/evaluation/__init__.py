"""Evaluation: metrics, scorecards, paired comparisons, `foothold evaluate`, cross-validation."""
