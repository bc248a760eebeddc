"""The synthetic park: the kinematic simulator the agent trains in (config, terrain, faults, lidar, legs and its compiled kernels)."""
