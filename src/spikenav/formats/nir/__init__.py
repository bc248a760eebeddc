"""The SWP network in NIR (Neuromorphic Intermediate Representation): export, and the planner rebuilt from a NIR file."""
