"""Offline learning: recordings to HDF5 dataset, SVR and CNN scorers, score maps, report."""
