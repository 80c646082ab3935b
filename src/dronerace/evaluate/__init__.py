"""Evaluation: suites, metrics, figures, report."""
