"""Test support, never imported by the product: stand-in graphs, synthetic data, waits."""
