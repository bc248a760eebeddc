"""File formats: our model files, the authors' data (read safely), the trial store."""
