"""Models: the SVR and the CNN, their features, splits, training and model files."""
