"""The Spiking Wavefront Planner: reference dynamics, event-driven engine and readouts."""
