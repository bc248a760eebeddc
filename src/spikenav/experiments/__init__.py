"""Experiments: reproductions of the paper's tables and figures (see the submodules)."""
